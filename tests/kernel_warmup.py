"""The kernels compiled once before a parallel test run, and the flight the
reproducibility test compares between a fresh compilation and numba's cache.

Under ``pytest -n``, every worker compiles each kernel it meets (the swarm step alone
takes two to three minutes on this machine kind), and the reproducibility test compiles
the step once more into an empty cache. So ``conftest.py`` compiles them first, in two
processes at once: one flies :data:`FLIGHT` (the swarm step), the other calls the other
kernels once (:data:`OTHER_KERNELS`). The workers then load them from the cache. When the
step was compiled there afresh (the cache held none), its flight is kept, and the
reproducibility test only has to fly it again from the cache.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

__all__ = ["FLIGHT", "OTHER_KERNELS", "RECORD_VARIABLE", "fly", "warm", "warmed_flight"]

#: 300 steps of 1000 UAVs of random traffic; prints the hash of every step's positions and
#: commands, and how many times the step came from numba's cache (0: compiled here).
FLIGHT = """
import hashlib
from wingfield.bench.cases import TOLERANCE, traffic_scenario
from wingfield.kernels import stepper
swarm = stepper.CompiledSwarm(traffic_scenario(1000, 7), cutoff_tolerance=TOLERANCE)
digest = hashlib.sha256()
for _ in range(300):
    swarm.step()
    digest.update(swarm.position.tobytes())
    digest.update(swarm.last_command.tobytes())
hits = sum(stepper._fly_steps.stats.cache_hits.values())
print(digest.hexdigest(), hits)
"""

#: One call of each of the other kernels the tests use, on small inputs of the same types.
OTHER_KERNELS = """
import numpy as np
from wingfield.campaign import CampaignSpec, fly_batch, sample_batch
from wingfield.campaign.simulator import unmitigated
from wingfield.kernels import field, stepper
from wingfield.kernels.neighbours import neighbour_pairs
rng = np.random.default_rng(0)
position = rng.uniform(-300.0, 300.0, (6, 2))
velocity = rng.normal(0.0, 15.0, (6, 2))
radius = np.full(6, 30.0)
field.cauchy_force_kernel(position, velocity, 30.0)
field.all_pairs_force(position, velocity, radius)
field.all_pairs_force(position[None], velocity[None], radius[None])
neighbour_pairs(position, 100.0)
start = rng.uniform(-500.0, 500.0, (2, 2, 2))
stepper.fly_encounters(start, -start, 15.0, 30.0, dt=0.1, max_steps=20)
stepper.one_uav_step(position[0], 0.0, 15.0, np.array([900.0, 0.0]), position[1:],
                     velocity[1:], radius[1:])
spec = CampaignSpec(name="warm-up", runs=2, seed=1)
setup = sample_batch(spec, np.arange(2, dtype=np.int64))
fly_batch(setup, spec.guidance, spec.dt)
fly_batch(setup, unmitigated(spec.guidance), spec.dt)
"""

#: The environment variable that tells the tests where the warm-up kept its flight.
RECORD_VARIABLE = "WINGFIELD_WARM_FLIGHT"


def fly(environment: dict[str, str]) -> tuple[str, int]:
    """Fly :data:`FLIGHT` in a fresh interpreter: ``(hash, cache hits)``."""
    completed = subprocess.run(
        [sys.executable, "-c", FLIGHT], capture_output=True, text=True, env=environment, check=True
    )
    digest, hits = completed.stdout.split()
    return digest, int(hits)


def warm(record: Path) -> str:
    """Compile the kernels in two processes at once and keep the flight in ``record``.

    Returns a one-line account. A process that fails is reported, not raised: the tests
    that need the kernel then fail with its error.
    """
    environment = dict(os.environ)
    processes = {
        name: subprocess.Popen(
            [sys.executable, "-c", script],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=environment,
        )
        for name, script in (("step", FLIGHT), ("others", OTHER_KERNELS))
    }
    failed = []
    for name, process in processes.items():
        output, errors = process.communicate()
        if process.returncode != 0:
            failed.append(f"{name}: {errors.strip().splitlines()[-1:] or ['failed']}")
        elif name == "step":
            digest, hits = output.split()
            record.write_text(json.dumps({"digest": digest, "hits": int(hits)}))
    return "; ".join(failed) if failed else "done"


def warmed_flight() -> tuple[str, int] | None:
    """The warm-up's flight, if this run had one: ``(hash, cache hits)``."""
    path = os.environ.get(RECORD_VARIABLE)
    if not path or not Path(path).is_file():
        return None
    record = json.loads(Path(path).read_text())
    return str(record["digest"]), int(record["hits"])
