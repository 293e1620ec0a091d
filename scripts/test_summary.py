#!/usr/bin/env python3
"""Reads every JUnit XML file under a directory and prints "N passed, N failed, N skipped".

Exit status 1 if any test failed or errored, or if no test ran. Errors count as failures, and so
does a suite-level error without a test case (a rostest node that died before its first test).
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def count(path: Path) -> tuple:
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.iter("testsuite")
    tests = failed = skipped = 0
    for suite in suites:
        case_failures = 0
        for case in suite.iter("testcase"):
            tests += 1
            if case.find("failure") is not None or case.find("error") is not None:
                case_failures += 1
            elif case.find("skipped") is not None:
                skipped += 1
        # a test node that crashed before running its cases is only an error count on the suite
        declared = int(suite.get("errors", 0)) + int(suite.get("failures", 0))
        extra = max(0, declared - case_failures)
        tests, failed = tests + extra, failed + case_failures + extra
    return tests, failed, skipped


def main() -> int:
    tests = failed = skipped = 0
    for path in sorted(Path(sys.argv[1]).rglob("*.xml")):
        try:
            t, f, s = count(path)
        except ET.ParseError as error:
            print("unreadable result file %s: %s" % (path, error))
            t, f, s = 1, 1, 0
        if f:
            print("failures in %s" % path)
        tests, failed, skipped = tests + t, failed + f, skipped + s
    passed = tests - failed - skipped
    print("%d passed, %d failed, %d skipped" % (passed, failed, skipped))
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
