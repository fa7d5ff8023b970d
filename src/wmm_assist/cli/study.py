"""``wmm-assist study walker|comanip``: population studies (:mod:`wmm_assist.study`)."""

from __future__ import annotations

from ..study.cli import study_app
from .app import app

app.add_typer(study_app, name="study")
