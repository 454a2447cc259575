"""The commanded velocity trajectory as CSV: what a real robot would be sent, one row a tick.

The file opens with ``#`` comment lines saying what each column is (:data:`HEADER_COMMENT`), then
a header row: ``t_s``, the base's body velocities ``v_x_mps, v_y_mps, omega_radps`` (base frame)
and one ``qd<i>_radps`` per arm joint. Fixed formatting so the same trajectory gives the same bytes:
``t_s`` in ``%.9g`` (exact for any tick time under 10^7 s), velocities in ``%.6f``
(:data:`VELOCITY_FORMAT`).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

BASE_COLUMNS = ("v_x_mps", "v_y_mps", "omega_radps")

#: Velocities to 1e-6 m/s or rad/s, absolute (chosen here: held for a 10 ms tick, the rounding
#: moves a joint or the base by at most 5e-9 rad or m, far below the 1 mm the evaluation resolves;
#: 31 % fewer bytes than ``%.9g``: smoke's CSVs scaled to the bowtie, 116 MB -> 80 MB).
VELOCITY_FORMAT = "%.6f"

#: The comment block at the top of every file (``#`` lines; ``numpy.loadtxt`` and pandas'
#: ``comment="#"`` skip them).
HEADER_COMMENT = """\
armstone commanded velocities: what the controller sent to the robot, one row per 100 Hz tick.
t_s: time from the layer start, s.
v_x_mps, v_y_mps: base linear velocity, m/s, in the base frame (x forward, y left, origin at the
  centre of the base footprint on the floor; not the world frame).
omega_radps: base yaw rate about the base z axis (up), rad/s.
qd<i>_radps: velocity of arm joint i (the URDF's joint order), rad/s.
Each command takes effect after the loop's actuation delay (simulate config delay.*)."""


def command_columns(n_joints: int) -> list[str]:
    """Header names: ``t_s``, the three base velocities, ``qd1_radps .. qd<n>_radps``."""
    return ["t_s", *BASE_COLUMNS, *(f"qd{i + 1}_radps" for i in range(n_joints))]


def write_commands_csv(path: str | Path, t_s: np.ndarray, u_cmd: np.ndarray) -> Path:
    """Write ``t_s`` (n,) and ``u_cmd`` (n, 3 + n_joints) as CSV with a header row.

    Raises
    ------
    ValueError
        If the shapes disagree.
    """
    t = np.asarray(t_s, dtype=np.float64).reshape(-1)
    u = np.asarray(u_cmd, dtype=np.float64)
    if u.ndim != 2 or u.shape[0] != len(t) or u.shape[1] < 3:
        raise ValueError(f"u_cmd must have shape ({len(t)}, 3 + n_joints), got {u.shape}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([t, u]), fmt=["%.9g"] + [VELOCITY_FORMAT] * u.shape[1], delimiter=",",
               header="".join(f"# {ln}\n" for ln in HEADER_COMMENT.splitlines()) + ",".join(command_columns(u.shape[1] - 3)),
               comments="")
    path.write_text(buf.getvalue())
    return path


def read_commands_csv(path: str | Path) -> tuple[list[str], np.ndarray]:
    """Read a file written by :func:`write_commands_csv`: header names and an (n, k) array."""
    path = Path(path)
    with path.open() as f:
        lines = iter(f)
        line = next(lines)
        skipped = 1
        while line.startswith("#"):
            line, skipped = next(lines), skipped + 1
        header = line.strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=skipped, ndmin=2)
    return header, data
