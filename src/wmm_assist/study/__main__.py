"""``python -m wmm_assist.study walker --users N ...`` (same as ``wmm-assist study``)."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
