"""Train the shipped detector weights of a task on rendered images (run once; minutes to hours).

    python -m ravs_joint.experiments.train_weights --task dsub --steps 3500 \\
        --out ravs_joint/perception/weights/dsub.pt

Both stages train together on :class:`ravs_joint.sim.datasets.RenderedSource` (D435 and acA2040
views, clutter in 75 % of them). The weights file is rewritten after every epoch, so an
interrupted run still leaves the latest weights.
"""

from __future__ import annotations

import argparse
import time

from ..bars import progress_bar
from ..perception.training import TrainParams, save, train
from ..sim.datasets import RenderedSource, load_task
from ..sim.textures import KINDS


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", required=True)
    ap.add_argument("--steps", type=int, default=3500, help="optimizer steps in all")
    ap.add_argument("--epochs", type=int, default=50)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--lr", type=float, default=0.01)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--init", default=None, help="continue from this weights file (e.g. a second, low learning-rate phase)")
    ap.add_argument("--table-weight", action="append", default=[], metavar="KIND=W",
                    help="show a table kind W times as often (e.g. mat=3: the cutting mat's grid lines)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    task = load_task(a.task)
    weights = {}
    for item in a.table_weight:
        kind, _, w = item.partition("=")
        if kind not in KINDS or not w.replace(".", "", 1).isdigit():
            ap.error(f"--table-weight {item}: expected KIND=W with KIND one of {', '.join(KINDS)}")
        weights[kind] = float(w)
    src = RenderedSource(task, table_weights=weights or None)
    params = TrainParams(epochs=a.epochs, batch=a.batch, lr=a.lr, steps_per_epoch=max(1, a.steps // a.epochs),
                         seed=a.seed, threads=a.threads)
    from ..perception.nets import LocatorNet, RefinerNet
    from ..perception.weights_io import load_weights
    previous = None
    if a.init:
        loc, ref, meta0 = load_weights(a.init)
        previous = {k: meta0.get(k) for k in ("steps_done", "minutes", "params")}
    else:
        loc, ref = LocatorNet(), RefinerNet()
    bar = progress_bar()
    t0 = time.time()

    def meta(epoch: int, stats: dict) -> dict:
        return {"task": task.name, "source": "rendered", "steps_done": epoch * params.steps_per_epoch, "params": vars(a),
                "minutes": (time.time() - t0) / 60, "previous": previous, **stats}

    def on_epoch(epoch: int, total: int, stats: dict) -> None:
        bar(epoch, total, stats)
        save(a.out, loc, ref, meta(epoch, stats))    # the nets train in place: the file is always the latest

    loc, ref, hist = train(src, params, init=(loc, ref), progress=on_epoch)
    save(a.out, loc, ref, meta(params.epochs, {"loss_history": hist}))

if __name__ == "__main__":
    main()
