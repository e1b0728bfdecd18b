"""The Python module's RCCD loss against a plain PyTorch Chamfer loss of the same points (torch.cdist and a
min over each direction, L2 on the matched residuals: what a PyTorch user writes first), forward + backward,
at 12,000 points a frame on a 256 x 256 grid. Run: PYTHONPATH=build/release/python /usr/bin/python3
tests/python/bench_chamfer.py [--points N] [--threads T]"""
import argparse
import time

import torch

import motionlab


def plain_chamfer(disp, past, cur, fut, extent=32.0, cell=0.25):
    # The same BEV-to-point motion (each point takes its cell's 2-D motion), then Chamfer both ways, both frames.
    h = disp.shape[2]
    ix = ((cur[:, 0] + extent) / cell).long().clamp(0, h - 1)
    iy = ((cur[:, 1] + extent) / cell).long().clamp(0, h - 1)
    m = disp[0][:, ix, iy].t()
    motion = torch.cat([m, torch.zeros(m.shape[0], 1)], 1)
    total = 0
    for warped, target in ((cur + motion, fut), (cur - motion, past)):
        d = torch.cdist(warped, target)
        total = total + d.min(1).values.pow(2).mean() + d.min(0).values.pow(2).mean()
    return total


def timed(fn, reps):
    fn()  # warm-up
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=12000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    g = torch.Generator().manual_seed(0)
    cur = (torch.rand(a.points, 3, generator=g) * 2 - 1) * torch.tensor([30.0, 30.0, 1.0])
    fut, past = cur + torch.tensor([0.5, 0.2, 0.0]), cur - torch.tensor([0.5, 0.2, 0.0])
    disp = torch.zeros(1, 2, 256, 256, requires_grad=True)

    values = {}

    def run_module(name, preset, **options):
        def f():
            disp.grad = None
            t, _ = motionlab.motion_loss(disp, past, cur, fut, preset=preset, threads=a.threads, **options)
            t.backward()
            values[name] = t.item()
        return f

    def run_plain():
        disp.grad = None
        t = plain_chamfer(disp, past, cur, fut)
        t.backward()
        values["plain"] = t.item()

    rows = [("motionlab rccd_smooth (RCCD + smoothness)", run_module("rccd", "rccd_smooth")),
            ("motionlab Chamfer-L2, past + future terms", run_module("l2", "chamfer_l2", past_term=True)),
            ("plain PyTorch Chamfer-L2 (torch.cdist)", run_plain)]
    print(f"{a.points} points a frame, {a.threads} threads, forward + backward, mean of {a.reps}:")
    for name, f in rows:
        print(f"  {name:45s} {1e3 * timed(f, a.reps):9.1f} ms")
    print(f"  the same Chamfer-L2 value: motionlab {values['l2']:.6f}, plain PyTorch {values['plain']:.6f}")


if __name__ == "__main__":
    main()
