"""The pure parts of the Python package: the HA law's schedule and adaptation, the reports'
number format and quantiles (no iceoryx2 needed)."""

import math
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from piezogait.api import Keep, OnOff, SamplePlan  # noqa: E402
from piezogait.ha import Ha, on_off_from_intervals  # noqa: E402
from piezogait.report import Histogram, rust_e9  # noqa: E402


class HaLaw(unittest.TestCase):
    def test_schedule_is_pulse_standby_then_duty_3_20(self):
        ha = Ha({"tau_p_s": 0.002, "tau_s_s": 0.01, "tau_d_s": 0.001, "f_d_hz": 100.0, "step_duration_s": 0.03})
        program, plan = ha.begin_iteration(1)
        self.assertEqual(program, OnOff(True, [0.002, 0.01, 0.011, 0.02, 0.021]))
        self.assertEqual(plan, SamplePlan(8_300_000, 8_300_000, 3, True))

    def test_a_measured_iteration_adapts_by_3_18_within_3_17(self):
        ha = Ha({"r": 0.5, "gamma_p": 0.01, "max_change_p_s": 0.001, "step_duration_s": 0.03})
        ha.begin_iteration(1)
        for i, y in enumerate([0.3, 0.3, 0.5]):
            self.assertEqual(ha.on_sample(i, 0, y), Keep())
        r = ha.report()
        self.assertAlmostEqual(r.error, 0.2)
        self.assertAlmostEqual(r.cost, 0.2 / 3)
        # gamma_p (r - y_p) = 0.002, limited to 0.001.
        self.assertAlmostEqual(ha.tau[0], 0.003)
        self.assertFalse(r.converged)

    def test_sensing_turns_off_after_the_hold(self):
        ha = Ha({"r": 0.5, "step_duration_s": 0.03, "sensing_off": {"hold_iterations": 2}})
        for k in (1, 2):
            ha.begin_iteration(k)
            for i in range(3):
                ha.on_sample(i, 0, 0.5)
        self.assertTrue(ha.report().converged)
        _, plan = ha.begin_iteration(3)
        self.assertEqual(plan.count, 0)

    def test_unknown_params_are_named(self):
        with self.assertRaisesRegex(ValueError, "gama_p"):
            Ha({"gama_p": 0.1})

    def test_intervals_merge(self):
        self.assertEqual(on_off_from_intervals([(0.0, 0.1), (0.05, 0.2), (0.3, 0.4)]), (True, [0.2, 0.3, 0.4]))


class Reports(unittest.TestCase):
    def test_numbers_print_as_rust_does(self):
        self.assertEqual(rust_e9(0.04554216109), "4.554216109e-2")
        self.assertEqual(rust_e9(1234.5), "1.234500000e3")
        self.assertEqual(rust_e9(math.nan), "NaN")

    def test_quantiles_within_one_percent(self):
        h = Histogram()
        for v in range(1, 1001):
            h.record(v)
        self.assertLessEqual(abs(h.quantile(0.5) - 500), 10)
        self.assertEqual(h.max, 1000)


if __name__ == "__main__":
    unittest.main()
