"""`swarmplan check`: plan every scenario of a folder and compare with its ``expect`` block.

Takes a folder: each ``*.yaml`` file under it (recursively, in sorted order, map files skipped) is loaded,
planned, run through the dense-time validator and compared with its ``expect`` block
(``spec/scenario-format.md``). Gives a table row per file, a JUnit XML report, and with ``update`` the
``expect`` blocks rewritten from the results. Promises: one file's failure (unreadable, invalid, a crash while
planning) is that file's row and never ends the run; a rewrite keeps every byte outside the ``expect`` block.

Modules: ``discovery`` (the scenario files of a folder), ``running`` (one scenario, the workers, the folder; it holds the
``plan_scenario`` and ``validate_plan`` the checks call), ``expect`` (comparing, rewriting), ``results`` (one
file's outcome), ``reports`` (JUnit XML, the table).
"""

from ...util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "expect": ["DEFAULT_TOLERANCE", "expect_block", "rewrite_expect"],
    "discovery": ["find_scenarios"],
    "reports": ["junit_xml"],
    "results": ["ScenarioResult"],
    "running": ["check_folder", "check_job", "check_scenario"],
})
