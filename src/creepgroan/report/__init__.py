"""Documents: a study computed and written up as one self-contained HTML report.

:func:`load_study` reads a study file (``docs/report.md``), :func:`build_report` computes
it and returns a :class:`Report` whose ``html`` is the document.
"""

from creepgroan.report.build import Report, build_report, continuation_available
from creepgroan.report.study import Study, load_study, loads_study

__all__ = ["Report", "Study", "build_report", "continuation_available", "load_study", "loads_study"]
