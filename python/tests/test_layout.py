"""The ctypes mirrors have exactly the Rust messages' layout: sizes, alignments, every
field's offset, the constants and the iceoryx2 type names. The Rust side is written by
``cargo test -p piezogait-tests --test python`` into the file named by
``PIEZOGAIT_RUST_LAYOUT``; without it these tests are skipped (run them through cargo)."""

import json
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from piezogait import messages as m  # noqa: E402

LAYOUT = os.environ.get("PIEZOGAIT_RUST_LAYOUT")


@unittest.skipUnless(LAYOUT, "PIEZOGAIT_RUST_LAYOUT not set: run through cargo test --test python")
class LayoutMatchesRust(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(LAYOUT) as f:
            cls.rust = json.load(f)

    def test_constants(self):
        self.assertEqual(m.PROTOCOL_VERSION, self.rust["protocol_version"])
        self.assertEqual(m.MAX_JOINTS_PER_LEG, self.rust["max_joints_per_leg"])
        self.assertEqual(m.MAX_TOGGLES, self.rust["max_toggles"])
        kinds = self.rust["observation_kinds"]
        self.assertEqual(
            (m.ITERATION_START, m.SAMPLE, m.SHUTDOWN, m.TICK),
            (kinds["IterationStart"], kinds["Sample"], kinds["Shutdown"], kinds["Tick"]),
        )
        self.assertEqual(
            (m.INJECT_APPLIED, m.INJECT_REFUSED, m.INJECT_REASON_BYTES),
            tuple(self.rust["inject"][k] for k in ("Applied", "Refused", "reason_bytes")),
        )
        actions = self.rust["program_actions"]
        self.assertEqual(
            (m.ACTION_KEEP, m.ACTION_ON_OFF, m.ACTION_ANALOG),
            (actions["Keep"], actions["OnOff"], actions["Analog"]),
        )

    def test_every_message_has_the_rust_layout(self):
        self.assertEqual(set(m.MESSAGES), set(self.rust["messages"]))
        for name, cls in m.MESSAGES.items():
            with self.subTest(message=name):
                rust = self.rust["messages"][name]
                ours = m.layout(cls)
                self.assertEqual(ours["size"], rust["size"])
                self.assertEqual(ours["align"], rust["align"])
                # Same fields at the same offsets (so in the same order).
                by_offset = lambda fields: sorted(fields.items(), key=lambda kv: kv[1])  # noqa: E731
                self.assertEqual(by_offset(ours["fields"]), by_offset(rust["fields"]))
                self.assertEqual(cls.type_name(), rust["type_name"])


class LayoutHelpers(unittest.TestCase):
    def test_layout_reports_offsets(self):
        lay = m.layout(m.Header)
        self.assertEqual(lay["fields"], {"protocol": 0, "_reserved": 4, "t_ns": 8, "seq": 16})

    def test_inject_reply_reads_its_reason(self):
        r = m.InjectReply()
        text = "refused the joint injection: leg: is 10".encode()
        r.reason[: len(text)] = list(text)
        r.reason_len = len(text)
        self.assertEqual(r.reason_text(), "refused the joint injection: leg: is 10")
        self.assertEqual(m.layout(m.InjectRequest)["fields"]["id"], 24)


if __name__ == "__main__":
    unittest.main()
