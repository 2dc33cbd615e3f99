"""table3.py: the paired comparison of two systems' trials, view by view, with known answers."""
import json
import os
import tempfile
import unittest

import table3


def rate(s, n):
    return {"rate": s / n, "ci95": [0.0, 1.0], "successes": s, "trials": n}


def report(systems, objects=("box",)):
    """A report.json of `systems`: {key: [success of view 0, 1, ...]}, every view of object 'box'."""
    rows, results = [], []
    for key, outcomes in systems.items():
        s, n = sum(outcomes), len(outcomes)
        rows.append({"key": key, "system": key, "total": rate(s, n), "per_object": {"box": rate(s, n)}})
        proposal, refine = key.split(" + ")
        for i, ok in enumerate(outcomes):
            results.append({"id": f"view_{i}", "object": "box", "proposal": proposal, "refine": refine, "success": ok})
    return {"table3": {"objects": list(objects), "rows": rows}, "results": results}


class PairedTest(unittest.TestCase):
    def test_sign_test(self):
        self.assertEqual(table3.sign_test_p(0, 0), 1.0)
        self.assertAlmostEqual(table3.sign_test_p(14, 1), 32 / 2 ** 15)  # 2 * (1 + 15) / 2^15
        self.assertAlmostEqual(table3.sign_test_p(1, 14), table3.sign_test_p(14, 1))
        self.assertEqual(table3.sign_test_p(3, 3), 1.0)

    def test_views_only_one_system_lifted_across_reports(self):
        with tempfile.TemporaryDirectory() as d:
            a = os.path.join(d, "a.json")
            b = os.path.join(d, "b.json")
            with open(a, "w") as f:
                json.dump(report({"gpnet + none": [True, False, False, True, True]}), f)
            with open(b, "w") as f:
                json.dump(report({"gpnet + visible": [True, True, True, False, True]}), f)
            rows, objects, trials = table3.load([a, b])
        self.assertEqual(table3.paired(trials, "gpnet + visible", "gpnet + none"), (5, 2, 1))
        lines = table3.orderings(rows, objects, trials)
        first = lines[0]
        # Higher by the totals, but 2 views against 1 is no evidence that Visible is better.
        self.assertTrue(first.startswith("- holds by the totals only, a tie by the paired test (p >= 0.05): "
                                         "GPNet + None < GPNet + Visible"), first)
        self.assertIn("paired on 5 views: gpnet + visible alone lifts 2, gpnet + none alone 1, sign test p = 1", first)
        # Without per-view results, no paired figure, and the totals are all there is.
        alone = table3.orderings(rows, objects, {})[0]
        self.assertNotIn("paired", alone)
        self.assertTrue(alone.startswith("- holds: GPNet + None < GPNet + Visible"), alone)

    def test_a_clear_win_holds_and_a_tie_meets_a_non_strict_ordering(self):
        none = [False] * 20 + [True] * 20
        visible = [True] * 40  # 20 views against 0: p = 2^-19
        with tempfile.TemporaryDirectory() as d:
            a = os.path.join(d, "a.json")
            with open(a, "w") as f:
                json.dump(report({"gpnet + none": none, "gpnet + visible": visible,
                                  "gpnet + srnet": visible, "gpnet + library": visible}), f)
            rows, objects, trials = table3.load([a])
        lines = table3.orderings(rows, objects, trials)
        self.assertTrue(lines[0].startswith("- holds: GPNet + None < GPNet + Visible"), lines[0])
        # Visible and SRNet tie: the strict ordering does not hold, the non-strict one does, unflagged.
        self.assertTrue(lines[1].startswith("- does not hold: GPNet + Visible < GPNet + SRNet"), lines[1])
        self.assertTrue(lines[2].startswith("- holds: GPNet + SRNet <= GPNet + Library"), lines[2])


if __name__ == "__main__":
    unittest.main()
