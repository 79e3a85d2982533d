"""Where the tests find the real MovingAI benchmark files, and the skip that says how to get them."""

import os
from pathlib import Path

import pytest

#: ``$MOVINGAI_DATA``, else ``../shared/data/movingai`` beside the checkout (the project does
#: not copy these files).
DATA = Path(os.environ.get("MOVINGAI_DATA")
            or Path(__file__).resolve().parents[2].parent / "shared/data/movingai")

HOW_TO_GET = (
    "the MovingAI MAPF benchmark (Stern et al., SoCS 2019) is read from {data} and is not part "
    "of this repository: download the maps (mapf-map.zip) and scenarios (mapf-scen-random.zip) "
    "from https://movingai.com/benchmarks/mapf.html and unpack them into {data}/maps and "
    "{data}/scen (or set MOVINGAI_DATA to the folder that holds maps/ and scen/)"
)


def need_data() -> Path:
    """The data folder, or skip the test saying where the data comes from and where it goes."""
    if not DATA.is_dir():
        pytest.skip(HOW_TO_GET.format(data=DATA))
    return DATA
