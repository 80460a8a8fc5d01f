"""The kernels compiled once before a parallel test run, and the flight the
reproducibility test compares between a fresh compilation and numba's cache.

Under ``pytest -n``, every worker would compile each kernel it meets, and the
reproducibility test compiles the step once more into an empty cache. So ``conftest.py``
compiles them first, in two processes at once: one flies :data:`FLIGHT` (the two-phase
step), the other compiles the other kernel families
(:func:`wingfield.sim.compilation.warm`). The workers then load them from the cache.
When the step was compiled there afresh (the cache held none), its flight is kept, and
the reproducibility test only has to fly it again from the cache.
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
from wingfield.bench.cases import compiled_flight, traffic_scenario
from wingfield.kernels import step
from wingfield.sim.compilation import warm
warm(["step"])
flight = compiled_flight(traffic_scenario(1000, 7))
digest = hashlib.sha256()
for _ in range(300):
    flight.step()
    digest.update(flight.state.position.tobytes())
    digest.update(flight.last_command.tobytes())
hits = sum(step.fly_steps.stats.cache_hits.values())
print(digest.hexdigest(), hits)
"""

#: The other kernel families, compiled (or loaded) once.
OTHER_KERNELS = """
from wingfield.sim.compilation import warm
warm(["onboard", "field", "neighbours"])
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
