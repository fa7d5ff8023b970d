"""Recordings (columnar logs in Parquet/CSV), the recording schema, ROS bag import, config files
and learned-model files. pyarrow and rosbags are imported only when used."""

from .config import dump_toml, from_mapping, load_config, to_mapping
from .modelfile import load_model, save_model
from .recording import Recording, RecordingBuilder
from .recording_files import load_recording, save_recording, sidecar_path
from .schema import (
    COMANIP_REQUIRED,
    PHASES,
    SCHEMA,
    SCHEMA_UNITS,
    WALKER_REQUIRED,
    ColumnSpec,
    validate_recording,
    with_tool_velocity,
)

__all__ = [
    "COMANIP_REQUIRED",
    "PHASES",
    "SCHEMA",
    "SCHEMA_UNITS",
    "WALKER_REQUIRED",
    "ColumnSpec",
    "Recording",
    "RecordingBuilder",
    "dump_toml",
    "from_mapping",
    "load_config",
    "load_model",
    "load_recording",
    "save_model",
    "save_recording",
    "sidecar_path",
    "to_mapping",
    "validate_recording",
    "with_tool_velocity",
]


def import_bag(*args, **kwargs):
    """Import a ROS 1/2 bag into a :class:`Recording` (see :mod:`wmm_assist.io.rosbag_import`)."""
    from .rosbag_import import import_bag as _import_bag

    return _import_bag(*args, **kwargs)
