"""The worked example examples/07_rig_to_design.py with its full durations (30 s of rig, 2 s checks): the
design from the identified response and the datasheet's, on the true plant with J at the true value and
+-20 % around it. Run from an empty folder: python benchmarks/rig_to_design.py"""

import runpy
from pathlib import Path

if __name__ == "__main__":
    runpy.run_path(
        str(Path(__file__).resolve().parents[1] / "examples" / "07_rig_to_design.py"),
        init_globals={"FULL": True},
        run_name="__main__",
    )
