import sys
from pathlib import Path

import pytest

# The distributed tests share helpers.py beside them (tests/ has no packages).
sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray (two CPUs, loopback only, as the driver starts it) shared by a test module;
    yields its temp dir, which names its processes."""
    from helpers import kill_run, short_tmp

    from parkzero.distributed import local_ray

    ray_tmp = short_tmp("pzray-")
    local_ray.start(num_cpus=2, temp_dir=ray_tmp)
    yield ray_tmp
    local_ray.stop()
    kill_run(ray_tmp)
