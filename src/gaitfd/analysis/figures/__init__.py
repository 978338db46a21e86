"""Figures for gait researchers: joint angles and moments, GRF, the paper's Figures 3–7, convergence.

Every function takes plain arrays / dicts, writes one PNG atomically (``gaitfd.io.atomic``) and
returns its Path. Conventions: time in s, angles in degrees (convert before calling), forces in N,
moments in N·m, lengths in m; the reference in black/grey, simulations in colour. Coordinate names
are those of ``gaitfd.model.segments.COORDINATES``; sign conventions are the model's (hip flexion
+, knee extension +, ankle dorsiflexion +, trunk backward lean +, shoulder flexion +, elbow
extension +), repeated in the panel titles. One module per figure family; :mod:`.style` holds
their shared look.
"""

from .convergence import history_rows, plot_convergence
from .feet import plot_feet_boundaries
from .grf import plot_grf
from .joints import plot_joint_angles, plot_joint_moments
from .sticks import LEFT_SEGMENTS, SEGMENTS, plot_stick_figures, stick_lines
from .style import coordinate_label
from .tracking import linear_trend, plot_base_coordinates, plot_coordinate, plot_normal_force

__all__ = ["LEFT_SEGMENTS", "SEGMENTS", "coordinate_label", "history_rows", "linear_trend",
           "plot_base_coordinates", "plot_convergence", "plot_coordinate", "plot_feet_boundaries", "plot_grf",
           "plot_joint_angles", "plot_joint_moments", "plot_normal_force", "plot_stick_figures",
           "stick_lines"]
