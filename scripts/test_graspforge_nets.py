#!/usr/bin/python3
"""Unit tests of graspforge_nets and the --check-baseline rule of train_gpnet (CTest `python_unit`):
  /usr/bin/python3 -m unittest discover -s scripts -p 'test_*.py'
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import graspforge_nets as gn  # noqa: E402
import protocol_subset  # noqa: E402
import table3  # noqa: E402
import train_gpnet  # noqa: E402
import train_srnet  # noqa: E402


def rot(axis, deg):
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = math.radians(deg)
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * (K @ K)


class RotationTest(unittest.TestCase):
    def test_nearest_rotation_is_a_rotation_near_its_input(self):
        rng = np.random.default_rng(1)
        R = rot([1, 2, 3], 40)
        Q = gn.nearest_rotation(R + 0.01 * rng.standard_normal((3, 3)))
        np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=1e-12)
        self.assertAlmostEqual(np.linalg.det(Q), 1.0, places=12)
        self.assertLess(gn.rotation_errors_deg(Q, R)[0], 2.0)
        # A reflection is projected onto a rotation (det +1), not kept.
        self.assertAlmostEqual(np.linalg.det(gn.nearest_rotation(np.diag([1.0, 1.0, -1.0]))), 1.0, places=12)

    def test_rotation_error_is_the_angle_and_half_turn_is_the_same_grasp(self):
        R = rot([0.3, -1, 0.2], 70)
        for deg in (0, 10, 30, 90, 150):
            e = gn.rotation_errors_deg(R @ rot([1, 1, 0], deg), R)[0]
            self.assertAlmostEqual(e, deg, delta=1e-4)  # arccos near 1 keeps ~1e-6 deg
        half = R * gn.HALF_TURN  # R Rz(pi)
        np.testing.assert_allclose(half, R @ rot([0, 0, 1], 180), atol=1e-12)
        self.assertAlmostEqual(gn.rotation_errors_deg(half, R)[0], 180.0, places=5)
        self.assertAlmostEqual(gn.rotation_errors_deg(half, R, half_turn=True)[0], 0.0, places=5)
        # 10 degrees from the half turn: 10 with the symmetry, 170 without.
        p = half @ rot([0, 0, 1], 10)
        self.assertAlmostEqual(gn.rotation_errors_deg(p, R, half_turn=True)[0], 10.0, places=5)
        self.assertAlmostEqual(gn.rotation_errors_deg(p, R)[0], 170.0, places=5)

    def test_loss_follows_the_same_symmetry(self):
        R = rot([1, 0, 1], 25)
        label = torch.tensor(np.concatenate([[0.1, 0.0, 0.5], R.reshape(-1)])[None])
        pred = torch.tensor(np.concatenate([[0.1, 0.0, 0.5], (R * gn.HALF_TURN).reshape(-1)])[None])
        self.assertAlmostEqual(float(gn.gpnet_loss(pred, label, 1, 1, half_turn=True)), 0.0, places=12)
        self.assertAlmostEqual(float(gn.gpnet_loss(pred, label, 1, 1)), 8.0, places=9)  # |Rz(pi) - I|_F^2

    def test_mean_rotation_with_half_turns_does_not_cancel(self):
        R = rot([0, 1, 0], 30)
        rs = [R @ rot([0, 0, 1], d) for d in (-5, 0, 5)]
        # The first label half turned: the mean must not depend on which branch a label was written in.
        mixed = np.stack([rs[0] * gn.HALF_TURN, rs[1], rs[2] * gn.HALF_TURN])
        m = gn.mean_rotation(mixed, half_turn=True)
        self.assertLess(gn.rotation_errors_deg(m, R, half_turn=True)[0], 1e-4)
        self.assertLess(gn.rotation_errors_deg(gn.mean_rotation(rs), R)[0], 1e-4)


class ViewFrameTest(unittest.TestCase):
    CENTRED = {"fx": 400.0, "fy": 400.0, "cx": 111.5, "cy": 111.5, "width": 224, "height": 224}

    def test_centred_principal_point_is_the_camera_frame(self):
        np.testing.assert_allclose(gn.view_rotation(self.CENTRED), np.eye(3), atol=1e-15)

    def test_view_axis_passes_through_the_image_centre(self):
        intr = dict(self.CENTRED, cx=40.0, cy=180.0)
        R = gn.view_rotation(intr)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        ray = np.array([(111.5 - 40.0) / 400.0, (111.5 - 180.0) / 400.0, 1.0])
        np.testing.assert_allclose(R @ (ray / np.linalg.norm(ray)), [0, 0, 1], atol=1e-12)
        # The smallest such rotation: its axis is perpendicular to the optical axis.
        w, V = np.linalg.eig(R)
        axis = np.real(V[:, np.argmin(np.abs(w - 1))])
        self.assertAlmostEqual(axis[2], 0.0, places=12)

    def test_label_in_view_frame_and_back(self):
        intr = dict(self.CENTRED, cx=60.0, cy=150.0)
        T = np.eye(4)
        T[:3, :3] = rot([1, -2, 0.5], 50)
        T[:3, 3] = [0.05, -0.02, 0.45]
        s = {"intrinsics": intr, "label12": list(T[:3, 3]) + list(T[:3, :3].reshape(-1))}
        y = np.asarray(gn.label12_in_view(s))
        R = gn.view_rotation(intr)
        np.testing.assert_allclose(R.T @ y[:3], T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(R.T @ y[3:].reshape(3, 3), T[:3, :3], atol=1e-12)
        # The grasp point is seen at the same pixel: the view camera is the camera turned about its centre.
        s_c = {"intrinsics": self.CENTRED, "label12": s["label12"]}
        np.testing.assert_allclose(gn.label12_in_view(s_c), s["label12"], atol=1e-12)


class PreprocessTest(unittest.TestCase):
    def test_nearest_indices_sample_pixel_centres(self):
        # docs/weights.md: source index floor((i + 0.5) * W_src / width).
        np.testing.assert_array_equal(gn.nearest_indices(224, 32), np.floor((np.arange(32) + 0.5) * 7).astype(int))
        np.testing.assert_array_equal(gn.nearest_indices(3, 6), [0, 0, 1, 1, 2, 2])
        np.testing.assert_array_equal(gn.nearest_indices(10, 10), np.arange(10))

    def test_background_outside_the_mask_and_without_depth(self):
        gray = np.full((4, 4), 255, np.uint8)
        depth = np.full((4, 4), 500, np.uint16)
        depth[0, 1] = 0
        mask = np.zeros((4, 4), np.uint8)
        mask[:2, :2] = 255
        spec = {"source": "depth", "height": 4, "width": 4, "offset": 0.4, "divisor": 0.1, "background": -7.0}
        out = gn.preprocess(gray, depth, mask, 0.001, spec)[0]
        self.assertAlmostEqual(float(out[0, 0]), 1.0, places=5)  # (0.5 - 0.4) / 0.1
        self.assertEqual(float(out[0, 1]), -7.0)  # no reading
        self.assertEqual(float(out[3, 3]), -7.0)  # off the mask
        g = gn.preprocess(gray, depth, mask, 0.001, dict(spec, source="gray", offset=0.5, divisor=0.25))[0]
        self.assertAlmostEqual(float(g[0, 1]), 2.0, places=5)  # gray needs no depth reading


class DistanceContractTest(unittest.TestCase):
    """The contract robust to camera distance (--contract relative, docs/weights.md): depth input and
    translation relative to the visible object's median depth."""
    INTR = {"fx": 400.0, "fy": 400.0, "cx": 60.0, "cy": 150.0, "width": 8, "height": 6}

    def frame(self, shift_units=0):
        depth = np.zeros((6, 8), np.uint16)
        mask = np.zeros((6, 8), np.uint8)
        mask[1:5, 2:6] = 255
        depth[1:5, 2:6] = 500 + np.arange(16, dtype=np.uint16).reshape(4, 4) * 3 + shift_units
        depth[1, 2] = 0  # no reading: not counted
        depth[0, 0] = 900  # off the mask: not counted
        return np.full((6, 8), 128, np.uint8), depth, mask

    def test_median_depth_known_answer(self):
        g, d, m = self.frame()
        # 15 readings 503, 506, ..., 545: the 8th is 524.
        self.assertAlmostEqual(gn.visible_median_depth(d, m, 0.001), 0.524, places=12)
        d[1, 2] = 500  # 16 readings: the mean of the 8th and 9th, (521 + 524) / 2
        self.assertAlmostEqual(gn.visible_median_depth(d, m, 0.001), 0.5225, places=12)

    def test_relative_depth_input_is_the_same_at_any_distance(self):
        spec = {"source": "depth", "height": 6, "width": 8, "offset": 0.0, "divisor": 0.01, "background": -3.0,
                "mask_threshold": 128, "depth_reference": "visible_median"}
        g, d, m = self.frame()
        near = gn.preprocess(g, d, m, 0.001, spec)
        g, d2, m = self.frame(shift_units=200)  # 20 cm further
        np.testing.assert_array_equal(near, gn.preprocess(g, d2, m, 0.001, spec))
        self.assertAlmostEqual(float(near[0, 1, 2]), -3.0)
        self.assertAlmostEqual(float(near[0, 4, 5]), (0.545 - 0.524) / 0.01, places=5)
        # The absolute contract sees the distance.
        absolute = dict(spec, depth_reference="none", offset=0.5)
        self.assertGreater(float(np.abs(gn.preprocess(g, d, m, 0.001, absolute)
                                        - gn.preprocess(g, d2, m, 0.001, absolute)).max()), 15.0)

    def test_translation_reference_and_label(self):
        g, d, m = self.frame()
        s = {"intrinsics": self.INTR, "depth_scale": 0.001}
        ref = gn.translation_reference(s, d, m)
        np.testing.assert_allclose(ref, 0.524 * np.array([(3.5 - 60) / 400, (2.5 - 150) / 400, 1]), atol=1e-15)
        T = np.eye(4)
        T[:3, :3] = rot([1, -2, 0.5], 50)
        T[:3, 3] = [0.05, -0.02, 0.45]
        s["label12"] = list(T[:3, 3]) + list(T[:3, :3].reshape(-1))
        for frame in ("view", "cam"):
            y = np.asarray(gn.label12_target(s, frame, ref))
            R = gn.view_rotation(self.INTR) if frame == "view" else np.eye(3)
            # gf::GpnetGraspInCamera: T_cam_grasp = R^T T_out_grasp, translation + reference.
            np.testing.assert_allclose(R.T @ y[:3] + ref, T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(R.T @ y[3:].reshape(3, 3), T[:3, :3], atol=1e-12)
        # The object and its grasp 20 cm further along the view axis: the same target.
        g, d2, m = self.frame(shift_units=200)
        ray = ref / ref[2]
        s2 = dict(s, label12=list(T[:3, 3] + 0.2 * ray) + s["label12"][3:])
        np.testing.assert_allclose(gn.label12_target(s2, "view", gn.translation_reference(s2, d2, m)),
                                   gn.label12_target(s, "view", ref), atol=1e-12)


class LabelCropTest(unittest.TestCase):
    """The contract's "crop" (gf::NetContract::crop) from the labels folders' labels.options.yaml."""

    def folder(self, root, name, size=160, margin=0.6):
        d = os.path.join(root, name)
        os.makedirs(os.path.join(d, "images", "gray"))
        with open(os.path.join(d, "labels.options.yaml"), "w") as f:
            f.write(f"# Resolved options of 'graspforge labels'\nsize: {size}  # px\ncrop_margin: {margin}  # m\n"
                    "depth_scale: 0.001  # m\ndepth_discontinuity_m: 0.01  # m\naugment: 4\n")
        return {"id": name + "_0", "_gray": os.path.join(d, "images", "gray", "x.png"), "depth_scale": 0.001,
                "intrinsics": {"width": size, "height": size}}

    def test_declared_when_every_folder_agrees(self):
        with tempfile.TemporaryDirectory() as root:
            crop, why = gn.label_crop([self.folder(root, "a"), self.folder(root, "b")])
            self.assertIsNone(why)
            self.assertEqual(crop, {"size": 160, "crop_margin": 0.6, "depth_scale": 0.001,
                                    "depth_discontinuity_m": 0.01})

    def test_none_without_options_or_when_folders_disagree(self):
        with tempfile.TemporaryDirectory() as root:
            a, b = self.folder(root, "a"), self.folder(root, "b", margin=0.3)
            crop, why = gn.label_crop([a, b])
            self.assertIsNone(crop)
            self.assertIn("different crops", why)
            os.remove(os.path.join(root, "b", "labels.options.yaml"))
            crop, why = gn.label_crop([b])
            self.assertIsNone(crop)
            self.assertIn("labels.options.yaml", why)
            # An image that is not the options' crop size (not a label crop).
            a["intrinsics"] = {"width": 96, "height": 72}
            crop, why = gn.label_crop([a])
            self.assertIsNone(crop)

    def test_absolute_specs_declare_their_depth_reference(self):
        s = {"id": "x", "depth_scale": 0.001}
        d = np.full((4, 4), 500, np.uint16)
        m = np.full((4, 4), 255, np.uint8)
        g = np.full((4, 4), 100, np.uint8)
        specs = gn.input_specs_from_data([s], 4, images=[(g, d, m)])
        self.assertEqual(specs[1]["depth_reference"], "none")
        self.assertNotIn("depth_reference", specs[0])


class CheckBaselineTest(unittest.TestCase):
    # The tiny run on the demo dataset (docs/weights.md): 19.0 mm vs Naive 60 mm, 21 deg vs constant 50.8 deg.
    GOOD = {"test_median_t_err_m": 0.019, "naive_median_t_err_m": 0.060,
            "test_median_r_err_deg": 21.1, "const_median_r_err_deg": 50.8}

    def test_passes_only_when_both_figures_beat_their_baselines(self):
        self.assertEqual(train_gpnet.check_baseline(self.GOOD), [])
        bad_t = dict(self.GOOD, test_median_t_err_m=0.061)
        self.assertEqual(len(train_gpnet.check_baseline(bad_t)), 1)
        bad_r = dict(self.GOOD, test_median_r_err_deg=92.0)  # --grasp-symmetry none measured 92 deg
        self.assertIn("rotation", train_gpnet.check_baseline(bad_r)[0])
        self.assertEqual(len(train_gpnet.check_baseline(dict(bad_r, test_median_t_err_m=0.07))), 2)

    def test_a_missing_figure_fails(self):
        for key in self.GOOD:
            f = dict(self.GOOD)
            del f[key]
            self.assertNotEqual(train_gpnet.check_baseline(f), [], key)
        f = dict(self.GOOD, const_median_r_err_deg=float("nan"))
        self.assertNotEqual(train_gpnet.check_baseline(f), [])


class NaiveBaselineTest(unittest.TestCase):
    """The Naive baseline train_gpnet reports is the runtime's: its defaults read from the binary, its
    position the one `graspforge infer --proposal naive` computes (with the random offset at 0)."""
    MANIFEST = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "runtime",
                            "labels", "box_a", "labels", "manifest.jsonl")

    def test_defaults_are_the_runtimes(self):
        d = gn.runtime_defaults("infer")
        self.assertGreater(d["naive_height_m"], 0)
        self.assertGreaterEqual(d["naive_offset_m"], 0)
        d2 = gn.runtime_defaults("evaluate")
        self.assertEqual(d2["infer.naive_height_m"], d["naive_height_m"])

    def test_position_matches_the_runtimes_naive_proposal(self):
        binary = gn.find_graspforge()
        height = gn.runtime_defaults("infer")["naive_height_m"]
        samples = gn.read_manifests([self.MANIFEST])
        with tempfile.TemporaryDirectory() as tmp:
            for s in samples[:3]:
                out = os.path.join(tmp, "grasp.json")
                subprocess.run([binary, "infer", "--labels", self.MANIFEST, "--sample", s["id"], "--proposal", "naive",
                                "--refine", "none", "--set", "naive_offset_m=0", "--quiet", "--out", out],
                               check=True, capture_output=True)
                with open(out) as f:
                    t_cpp = np.asarray(json.load(f)["T_cam_grasp"], dtype=np.float64)[:3, 3]
                t_py = gn.naive_translation(s, np.random.default_rng(0), height, 0.0)
                self.assertLess(np.linalg.norm(t_py - t_cpp), 1e-4, s["id"])


FIXTURE_MANIFEST = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "runtime",
                                "labels", "box_a", "labels", "manifest.jsonl")


class PresetTest(unittest.TestCase):
    """--tiny stays what CI and the committed fixtures were made with; --preset cpu fills only the
    arguments left unset, as --tiny does (docs/weights.md)."""

    def resolved(self, *flags, script=train_gpnet):
        with tempfile.TemporaryDirectory() as tmp:
            args = gn.common_args("t").parse_args(["--labels", FIXTURE_MANIFEST, "--out", tmp, *flags])
            gn.setup(args, script.TINY, cpu_preset=script.CPU)
        return args

    def test_tiny_is_unchanged(self):
        a = self.resolved("--tiny")
        self.assertEqual((a.arch, a.size, a.batch, a.lr, a.lr_schedule, a.max_steps, a.validate_every),
                         ("tiny", 32, 32, 2e-3, "cosine", 1000, 0))
        self.assertEqual(torch.get_num_threads(), 1)
        self.assertEqual(self.resolved("--tiny", script=train_srnet).max_steps, 600)

    def test_cpu_preset_and_an_explicit_flag_over_it(self):
        a = self.resolved("--preset", "cpu")
        self.assertEqual((a.arch, a.size, a.batch, a.lr, a.lr_schedule, a.max_steps, a.validate_every),
                         ("resnet18", 64, 32, 1e-3, "cosine", 1500, 0))
        self.assertEqual(torch.get_num_threads(), 1)
        self.assertEqual(self.resolved("--preset", "cpu", script=train_srnet).max_steps, 2000)
        b = self.resolved("--preset", "cpu", "--max-steps", "7", "--size", "96")
        self.assertEqual((b.arch, b.size, b.max_steps), ("resnet18", 96, 7))
        self.assertEqual(self.resolved().arch, "resnet34")  # no preset: the paper's

    def test_tiny_and_preset_exclude_each_other(self):
        with self.assertRaises(SystemExit):
            self.resolved("--tiny", "--preset", "cpu")


class ProtocolSubsetTest(unittest.TestCase):
    """scripts/protocol_subset.py: the unaugmented samples of the chosen splits, in manifest order; lines
    verbatim beside the manifest, paths rewritten relative to the output elsewhere."""

    @staticmethod
    def sample(i, split, augmented):
        return {"id": f"s{i}", "split": split, "augmentation": {"augmented": augmented},
                "gray": f"objects/o/gray/{i}.png", "mesh": "objects/o/mesh.ply", "x": 0.1 + i}

    def test_views_of_the_protocol_splits(self):
        rows = [self.sample(0, "train", False), self.sample(1, "test", False), self.sample(2, "test", True),
                self.sample(3, "val", False), self.sample(4, "val", True), self.sample(5, "test", False)]
        with tempfile.TemporaryDirectory() as tmp:
            data = os.path.join(tmp, "data")
            os.makedirs(data)
            manifest = os.path.join(data, "manifest.jsonl")
            with open(manifest, "w") as f:
                f.writelines(json.dumps(r) + "\n" for r in rows)
            with open(manifest) as f:
                lines = f.readlines()
            beside = protocol_subset.protocol_lines(manifest, ["test", "val"], data)
            self.assertEqual([line for _, line in beside], [lines[1], lines[3], lines[5]])
            elsewhere = protocol_subset.protocol_lines(manifest, ["test"], os.path.join(tmp, "eval"))
            got = [json.loads(line) for _, line in elsewhere]
            self.assertEqual([s["id"] for s in got], ["s1", "s5"])
            self.assertEqual(got[0]["gray"], os.path.join("..", "data", "objects", "o", "gray", "1.png"))
            self.assertEqual(got[0]["mesh"], os.path.join("..", "data", "objects", "o", "mesh.ply"))
            self.assertEqual(got[0]["x"], 1.1)


class Table3Test(unittest.TestCase):
    """scripts/table3.py: issue 13's orderings on report rows (totals; Library's keep rule per object)."""

    @staticmethod
    def row(key, per_object, ci=(0.0, 1.0)):
        rate = lambda s, n: {"successes": s, "trials": n, "rate": s / n, "ci95": list(ci)}  # noqa: E731
        tot_s, tot_n = sum(s for s, _ in per_object.values()), sum(n for _, n in per_object.values())
        return {"key": key, "system": key, "per_object": {o: rate(*v) for o, v in per_object.items()},
                "total": rate(tot_s, tot_n), "failures": {}}

    def test_orderings(self):
        objs = ["sugar", "cracker"]
        rows = {k: self.row(k, {"sugar": (s, 100), "cracker": (c, 10)}) for k, s, c in [
            ("gpnet + none", 50, 5), ("gpnet + visible", 60, 6), ("gpnet + srnet", 55, 6), ("gpnet + library", 70, 7),
            ("naive + visible", 40, 4), ("library + none", 100, 10), ("library + visible", 97, 10),
            ("library + srnet", 98, 9)]}
        lines = table3.orderings(rows, objs)
        self.assertTrue(lines[0].startswith("- holds: GPNet + None < GPNet + Visible"), lines[0])
        self.assertTrue(lines[1].startswith("- does not hold: GPNet + Visible < GPNet + SRNet"), lines[1])
        self.assertIn("intervals overlap", lines[1])
        self.assertTrue(lines[3].startswith("- holds: full system above Naive + Visible"), lines[3])
        self.assertTrue(lines[4].startswith("- not measured: full system above Naive + SRNet"), lines[4])
        keep = lines[-1]
        self.assertTrue(keep.startswith("- does not hold: Library proposals keep"), keep)
        self.assertIn("library + srnet on cracker: 90.0 against 100.0", keep)
        self.assertNotIn("library + visible on", keep)  # 97 of 100: kept
        md = "\n".join(table3.table(rows, objs))
        self.assertIn("| gpnet + none | 50.0 [0, 100] (69) | 50.0 [0, 100] (100) | 50.0 [0, 100] (76) 55/110 |", md)


if __name__ == "__main__":
    unittest.main()


class SRNetLearnsTest(unittest.TestCase):
    """The SRNet of every preset but --tiny (a ResNet-18 head: 512 features to θ) must learn. Its head
    of old (small random weights, no gain, no mean shape, no warm-up) moved θ by ~lr·512 a step, blew up
    in the first epoch of the CPU preset (mean loss 205 m²) and ended worse than an object-sized sphere on
    held-out views of its own training boxes. A short run on the fixture's two boxes, scored on the
    views it trained on, must beat both the sphere and the mean shape (telling the boxes apart)."""
    STEPS = 40

    def short_run(self, old_head=False):
        torch.manual_seed(0)
        with tempfile.TemporaryDirectory() as tmp:
            args, layers, (train, _, _) = train_srnet.resolve(
                ["--labels", FIXTURE_MANIFEST, FIXTURE_MANIFEST.replace("box_a", "box_b"), "--out", tmp,
                 "--preset", "cpu", "--size", "32", "--batch", "18", "--max-steps", str(self.STEPS),
                 "--mean-shape-steps", "20", "--quiet"])
            if old_head:
                args.head_gain, args.mean_shape_steps, args.warmup_steps = None, 0, 0
            targets = gn.srnet_targets(train, args.target_points, None, args.seed)
            images = gn.load_images(train)
            specs = gn.input_specs_from_data(train, args.size, args.background, images)
            # 20 copies of the 18 training views: 20 steps an epoch, so that fit checkpoints twice, not 40 times.
            train_ds = gn.LabelsDataset(train * 20, specs, targets * 20, args.frame, images=images * 20)
            views = gn.LabelsDataset(train, specs, targets, args.frame, images=images)
            model, _ = train_srnet.make_model(args, layers, train_ds)
            log = gn.fit(args, "srnet", model, train_ds, train_srnet.make_step_loss(args, layers), lambda m: {})
        eval_pts = gn.sphere_points(1, 1024, torch.Generator().manual_seed(12345))
        base = gn.SRNet("tiny", layers)  # the learned base θ alone: the shape every image would get
        with torch.no_grad():
            learned = np.median(train_srnet.chamfers(model, views, layers, eval_pts, 1024, "cpu"))
            base.theta_base.copy_(model.theta_base)
            mean = float(np.median(gn.chamfer(gn.hof_apply(base.theta_base.expand(len(views), -1),
                                                           eval_pts.expand(len(views), -1, -1), layers),
                                              views.targets[:, :1024]).numpy()))
        sphere = np.median(train_srnet.sphere_chamfer(views.targets, eval_pts, 1024))
        return learned, mean, sphere, log

    def test_a_short_run_beats_the_sphere_and_the_mean_shape_on_its_training_views(self):
        learned, mean, sphere, log = self.short_run()
        self.assertEqual(log[-1]["steps"], self.STEPS)
        self.assertLess(max(e["train_loss"] for e in log), 1e-3, "blew up: " + str([e["train_loss"] for e in log]))
        self.assertLess(learned, sphere)
        self.assertLess(learned, 0.8 * mean, f"learned {learned * 1e6:.0f} mm², mean shape {mean * 1e6:.0f} mm²")
