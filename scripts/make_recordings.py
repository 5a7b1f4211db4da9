"""Regenerate the scripted recordings in ``auv_ray/data/recordings`` (one per Table 3.3 class).

python scripts/make_recordings.py [OUT_DIR]
"""

import sys
from pathlib import Path

from auv_ray.interpret.scripted_drivers import make_recordings

if __name__ == "__main__":
    out = (
        Path(sys.argv[1])
        if len(sys.argv) > 1
        else Path(__file__).resolve().parents[1] / "auv_ray" / "data" / "recordings"
    )
    for path in make_recordings(out):
        print(f"{path} ({path.stat().st_size // 1024} KiB)")
