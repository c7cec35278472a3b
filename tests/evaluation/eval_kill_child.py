"""Child process of test_kill_resume: an eval run on the fake plane simulator, slowed down so the
parent can kill it mid-run. Usage: python eval_kill_child.py OUT POLICY DELAY_S [WORKERS]"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from eval_fakes import PlaneSim, episodes

from panovln_cli.config import load_config
from panovln_cli.evaluation import evaluate as ev


class SlowPlane(PlaneSim):
    delay = 0.0

    def step(self, action):
        time.sleep(self.delay)
        return super().step(action)


def main() -> None:
    out, policy, delay = sys.argv[1], sys.argv[2], float(sys.argv[3])
    SlowPlane.delay = delay
    eps = episodes(8)
    ev.load_episodes = lambda cfg, progress=None, build=True: (eps, None)
    ev.build_simulator = lambda cfg, scenes_dir: SlowPlane()
    ev.evaluate(load_config(None, [f"policy.name={policy}"]), out)


if __name__ == "__main__":
    main()
