"""Every message the package shows a Python user, checked for CLI words.

The library names a setting by its CLI flag (`--losses FIT.json`); the package turns that into
its keyword (`losses=FIT.json`). Every `EvldError` a native function raises and every
`EvldWarning` issued while the tests run is recorded here, and the session fails if one names
a `--flag`, or if a whole run saw too few messages for the check to mean anything.
"""

import functools
import re
import warnings

import evld
from evld import _native

#: A CLI flag: `--` and a lowercase name, not inside a word (`-r--r--`) or a path (`a--b`).
FLAG = re.compile(r"(?<![\w\-/.])--[a-z][a-z0-9-]*")

MESSAGES = []


def _recording(function):
    @functools.wraps(function)
    def recorded(*args, **kwargs):
        try:
            result = function(*args, **kwargs)
        except evld.EvldError as e:
            MESSAGES.append(("error", function.__name__, str(e)))
            raise
        for kind, text in getattr(result, "warnings", None) or []:
            MESSAGES.append(("warning", function.__name__, text))
        return result

    return recorded


for _name in dir(_native):
    _value = getattr(_native, _name)
    if callable(_value) and not isinstance(_value, type):
        setattr(_native, _name, _recording(_value))

_show = warnings.showwarning


def pytest_sessionfinish(session, exitstatus):
    named = [m for m in MESSAGES if FLAG.search(m[2])]
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    errors = sum(1 for m in MESSAGES if m[0] == "error")
    if named:
        for kind, where, text in named:
            reporter.write_line(f"a Python {kind} ({where}) names a CLI flag: {text}", red=True)
        session.exitstatus = 1
    # A whole run raises and warns plenty; a check that saw nothing checked nothing.
    elif session.testscollected >= 40 and not session.config.option.keyword and errors < 15:
        reporter.write_line(f"only {errors} evld errors were seen: the flag check is not wired", red=True)
        session.exitstatus = 1
    elif reporter is not None:
        reporter.write_line(f"{errors} evld errors and {len(MESSAGES) - errors} warnings checked: no CLI flag named")
