"""The Python module `motionlab` (src/python/module.cpp) as a PyTorch user calls it: the golden values of the
reference, equality with `motionlab loss eval`, gradients by finite differences (torch.autograd.gradcheck in
float64), and bad arguments as ValueErrors that name the argument. Run by ctest (Python.Module) with
PYTHONPATH=<build>/python, MOTIONLAB_BIN and MOTIONLAB_GOLDEN set."""
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np
import torch

import motionlab

GOLDEN = os.environ.get("MOTIONLAB_GOLDEN", "")
BIN = os.environ.get("MOTIONLAB_BIN", "")


def load_json(path):
    with open(path) as f:
        return json.load(f)


def golden(name):
    return torch.from_numpy(np.load(os.path.join(GOLDEN, name + ".npy")))


def golden_inputs():
    d = golden("disp_pred").float()
    d = d.unsqueeze(0) if d.dim() == 3 else d
    return (d.clone().requires_grad_(True), golden("pc_past").float(), golden("pc_current").float(),
            golden("pc_future").float(), golden("non_empty_map"))


def random_world(seed, n=60, extent=3.5):
    g = torch.Generator().manual_seed(seed)
    cur = (torch.rand(n, 3, generator=g, dtype=torch.float64) * 2 - 1) * extent
    cur[:, 2] = cur[:, 2] * 0.1
    shift = torch.tensor([0.4, -0.3, 0.0], dtype=torch.float64)
    fut = cur + shift + 0.05 * torch.randn(n, 3, generator=g, dtype=torch.float64)
    past = cur - shift + 0.05 * torch.randn(n, 3, generator=g, dtype=torch.float64)
    return past.float(), cur.float(), fut.float()


SMALL = dict(x_range=[-4, 4], y_range=[-4, 4], voxel_size=[0.5, 0.5, 0.4])


class Golden(unittest.TestCase):
    def test_ccd_cvpr_reproduces_the_reference_values_and_gradients(self):
        want = load_json(os.path.join(GOLDEN, "expected.json"))
        for name, epoch in (("ccd_no_reweight", 1), ("ccd_reweight", 20)):
            disp, past, cur, fut, ne = golden_inputs()
            total, terms = motionlab.motion_loss(disp, past, cur, fut, non_empty=ne, preset="ccd_cvpr", epoch=epoch)
            w = want[name + "_exact_nn"]
            self.assertAlmostEqual(total.item(), w["loss"], delta=1e-5 * w["loss"])
            self.assertIn("chamfer_future", terms)
            total.backward()
            grad = torch.from_numpy(np.load(os.path.join(GOLDEN, w["grad_file"]))).reshape(disp.shape)
            self.assertLess((disp.grad - grad).abs().max().item(), 1e-6, name)
            self.assertAlmostEqual(disp.grad.abs().sum().item(), w["grad_abs_sum"], delta=1e-5)

    def test_fgbg_seg_loss_reproduces_the_reference(self):
        want = load_json(os.path.join(GOLDEN, "expected.json"))["fgbg_seg_loss"]
        logits = golden("fgbg_logits").float()
        logits = (logits.unsqueeze(0) if logits.dim() == 3 else logits).clone().requires_grad_(True)
        v = motionlab.fgbg_seg_loss(logits, golden("pc_current").float(), golden("point_labels"))
        self.assertAlmostEqual(v.item(), want["loss"], delta=1e-5 * want["loss"])
        v.backward()
        grad = golden("fgbg_seg_grad").reshape(logits.shape)
        self.assertLess((logits.grad - grad).abs().max().item(), 1e-7)


@unittest.skipUnless(BIN, "MOTIONLAB_BIN is not set")
class SameAsLossEval(unittest.TestCase):
    def test_value_and_gradient_equal_the_cli(self):
        for preset, opts, cli in (
                ("rccd_smooth", dict(penalty={"name": "barron", "alpha": 0}, epoch=20),
                 ["penalty.name=barron", "penalty.alpha=0", "epoch=20"]),
                ("chamfer_gm", dict(static_weight=0.01, penalty={"scale": 0.5}),
                 ["static_weight=0.01", "penalty.scale=0.5"]),
                ("rccd", dict(penalty_warmup_epochs=2, epoch=2), ["penalty_warmup_epochs=2", "epoch=2"])):
            with tempfile.TemporaryDirectory() as tmp:
                out = os.path.join(tmp, "r.json")
                subprocess.run([BIN, "loss", "eval", "--loss", preset, "--inputs", GOLDEN, "--out", out] + cli,
                               check=True, capture_output=True)
                ref = load_json(out)
                ref_grad = torch.from_numpy(np.load(os.path.join(tmp, "grad.npy")))
            disp, past, cur, fut, ne = golden_inputs()
            total, terms = motionlab.motion_loss(disp, past, cur, fut, non_empty=ne, preset=preset, **opts)
            total.backward()
            self.assertEqual(total.item(), ref["loss"], preset)
            for k, v in ref["terms"].items():
                self.assertAlmostEqual(terms[k], v, delta=1e-12, msg=k)
            self.assertEqual((disp.grad.reshape(ref_grad.shape) - ref_grad).abs().max().item(), 0.0, preset)


class Gradients(unittest.TestCase):
    def test_every_preset_passes_gradcheck_in_float64(self):
        past, cur, fut = random_world(1)
        for preset in motionlab.presets():
            for epoch in (1, 20):  # before and after the confidence weights start
                disp = (0.1 * torch.randn(1, 2, 16, 16, dtype=torch.float64)).requires_grad_(True)
                ne = torch.ones(16, 16)
                f = lambda d: motionlab.motion_loss(d, past, cur, fut, non_empty=ne, preset=preset, epoch=epoch,
                                                    static_points=cur[:10], **SMALL)[0]
                self.assertTrue(torch.autograd.gradcheck(f, (disp,), eps=1e-6, atol=1e-5), (preset, epoch))

    def test_each_term_is_differentiable_alone_and_they_sum_to_the_total(self):
        past, cur, fut = random_world(4)
        disp = (0.1 * torch.randn(1, 2, 16, 16, dtype=torch.float64)).requires_grad_(True)
        static = random_world(5, n=30)[1]  # other cells than the moving points' (the static term skips theirs)
        total, t = motionlab.motion_loss(disp, past, cur, fut, preset="rccd_smooth", static_points=static,
                                         static_weight=0.5, term_tensors=True, **SMALL)
        for k in ("chamfer_future", "chamfer_past", "smooth", "static"):
            self.assertTrue(torch.is_tensor(t[k]) and t[k].requires_grad, k)
        parts = t["chamfer_future"] + t["chamfer_past"] + t["smooth"] + 0.5 * t["static"]
        self.assertAlmostEqual(parts.item(), total.item(), delta=1e-12)
        f = lambda d: motionlab.motion_loss(d, past, cur, fut, preset="rccd_smooth", term_tensors=True, **SMALL)[1]["smooth"]
        self.assertTrue(torch.autograd.gradcheck(f, (disp,), eps=1e-6, atol=1e-5))

    def test_every_penalty_passes_gradcheck(self):
        r = (torch.randn(40, 3, dtype=torch.float64) * 1.5).requires_grad_(True)
        for name in motionlab.penalties():
            self.assertTrue(torch.autograd.gradcheck(lambda x: motionlab.penalty(x, name=name, scale=0.7), (r,)), name)

    def test_the_loss_trains_a_motion_field_toward_the_true_shift(self):
        past, cur, fut = random_world(2, n=400)
        disp = torch.zeros(1, 2, 16, 16, requires_grad=True)
        opt = torch.optim.Adam([disp], lr=0.05)
        for _ in range(150):
            opt.zero_grad()
            loss, _ = motionlab.motion_loss(disp, past, cur, fut, preset="chamfer_l1", **SMALL)
            loss.backward()
            opt.step()
        _, terms = motionlab.motion_loss(disp, past, cur, fut, preset="chamfer_l1", **SMALL)
        self.assertGreater(terms["motion_length"], 0.3)  # the true shift is 0.5 m


class BadArguments(unittest.TestCase):
    def setUp(self):
        self.past, self.cur, self.fut = random_world(3)
        self.disp = torch.zeros(1, 2, 16, 16)

    def call(self, **kw):
        return motionlab.motion_loss(self.disp, self.past, self.cur, self.fut, **{**SMALL, **kw})

    def assertNames(self, what, fn):
        with self.assertRaises(ValueError) as e:
            fn()
        self.assertIn(what, str(e.exception))
        self.assertNotIn("\n", str(e.exception))

    def test_each_bad_argument_is_a_value_error_naming_it(self):
        self.assertNames("smooth_wieght", lambda: self.call(smooth_wieght=1.0))
        self.assertNames("penalty.name", lambda: self.call(penalty={"name": "huber_ish"}))
        self.assertNames("smooth_k", lambda: self.call(smooth_k=0))
        self.assertNames("combination", lambda: self.call(combination="sum"))
        self.assertNames("preset", lambda: self.call(preset="no_such"))
        self.assertNames("search", lambda: self.call(search="fast"))
        self.assertNames("epoch", lambda: self.call(epoch="two"))
        self.assertNames("current", lambda: motionlab.motion_loss(self.disp, self.past, self.cur[:, :2], self.fut, **SMALL))
        self.assertNames("future", lambda: motionlab.motion_loss(self.disp, self.past, self.cur, [self.fut, self.fut], **SMALL))
        self.assertNames("disp", lambda: motionlab.motion_loss(torch.zeros(1, 2, 8, 8), self.past, self.cur, self.fut, **SMALL))
        self.assertNames("disp", lambda: motionlab.motion_loss(torch.zeros(2, 16, 16, dtype=torch.int64), self.past, self.cur, self.fut, **SMALL))
        self.assertNames("residual", lambda: motionlab.penalty(torch.zeros(4, 2)))
        self.assertNames("penalty.scale", lambda: motionlab.penalty(torch.zeros(4, 3), scale=-1))
        self.assertNames("labels", lambda: motionlab.fgbg_seg_loss(torch.zeros(2, 16, 16), self.cur, torch.ones(3), **SMALL))
        with self.assertRaises(TypeError):
            motionlab.motion_loss(self.disp, self.past)

    def test_a_batch_takes_lists_and_reports_skipped_samples(self):
        disp = torch.zeros(2, 2, 16, 16)
        _, terms = motionlab.motion_loss(disp, [self.past, self.past], [self.cur, self.cur[:0]], [self.fut, self.fut], **SMALL)
        self.assertEqual(terms["skipped_samples"], 1)


if __name__ == "__main__":
    unittest.main()
