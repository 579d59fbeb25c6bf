"""brittle study's report: a failed part is reported as failed, the other parts as tables
beside the paper's values (cases.study.report)."""
from brittle.cases.study import report
from brittle.lab.paper import PAPER


def test_report_lists_a_failed_part_and_keeps_the_others():
    results = {"reference": {"specimen_elements": 91612, "energy": 0.1517, "analytic": 0.15167,
                             "interface": "bonded"},
               "ucs": {"error": "RuntimeError: unstable"}}
    text = report(results, "fast", 12.0)
    assert "## FE reference" in text and f"| specimen energy (J/m) | 0.1517 | {PAPER['reference']['energy']} |" in text
    assert "## ucs: FAILED" in text and "`RuntimeError: unstable`" in text
    assert "## Uniaxial compression" not in text
