"""Everything a results folder holds: the folder itself and summary.json (:mod:`.folder`), the .sto
files of the inverse stage and the cases (:mod:`.files`), the inverse summary (:mod:`.summary`), the
figures and report rebuilt from the saved files (:mod:`.figures`).

Every file is written atomically (temporary file, then rename): an interrupted run leaves complete
files or none, never a truncated one.
"""

from .figures import feet_figure, inverse_figures, make_figures, rebuild_report
from .files import (GRF_NAMES, JOINTS, coordinates_table, write_case_files, write_grf, write_id, write_ik,
                    write_reference_files)
from .folder import make_out_dir, prepare_out_dir, read_json, write_json
from .summary import OPENSIM_NAMES, inverse_summary, reference_comparison

__all__ = ["GRF_NAMES", "JOINTS", "OPENSIM_NAMES", "coordinates_table", "feet_figure", "inverse_figures", "inverse_summary",
           "make_figures", "make_out_dir", "prepare_out_dir", "read_json", "rebuild_report",
           "reference_comparison", "write_case_files", "write_grf", "write_id", "write_ik",
           "write_json", "write_reference_files"]
