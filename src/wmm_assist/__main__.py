"""``python -m wmm_assist`` runs the ``wmm-assist`` command."""

from .cli import main

if __name__ == "__main__":
    main()
