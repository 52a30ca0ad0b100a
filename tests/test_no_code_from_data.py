"""Data is never code: no module of src/ unpickles, unmarshals, evaluates, loads YAML
unsafely, runs a shell or imports a computed name, except the allow-listed uses below,
each with the reason it reads no file.

The scan works on Python's tokens (comments and strings are not code), so a docstring
may say "pickle" and a method may be called ``_eval``; it is itself tested on planted code.
"""

import io
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "armtrack"

#: Modules that deserialize code or data which can hold code.
_MODULES = {"pickle", "_pickle", "cPickle", "cloudpickle", "dill", "shelve", "marshal", "jsonpickle"}
#: yaml's loaders that build arbitrary Python objects (``yaml.safe_load`` builds none).
_YAML_LOADS = {"load", "load_all", "full_load", "full_load_all", "unsafe_load", "unsafe_load_all"}

#: (file under src/armtrack, rule) -> why it is no door. A stale entry fails the test too.
ALLOWED = {
    ("_lazy.py", "import_module("):
        "imports armtrack's own modules named by the package's constant table of exports, never by a file",
    ("control/registry.py", "import_module("):
        "imports armtrack.control.<module> for the constant BUILTIN_CONTROLLERS table, never a name from a file",
    ("_user_modules.py", "import_module("):
        "imports the modules the user names on the command line (--import) of this run, and in a study's "
        "workers those same names sent by their coordinator; never a name read from a file or a study folder",
    ("cli/_shared.py", "__import__("):
        "help-text placeholders import fixed armtrack packages (string literals) when help is printed",
}


def scan(source: str) -> list[tuple[int, str]]:
    """(line, rule) of every forbidden use in Python ``source``; rules: ``pickle``,
    ``marshal`` (and the other modules of ``_MODULES``, by name), ``eval(``, ``exec(``,
    ``yaml.load(`` (any unsafe loader), ``shell=True``, ``allow_pickle=True``,
    ``__import__(``, ``import_module(``."""
    toks = [t for t in tokenize.generate_tokens(io.StringIO(source).readline)
            if t.type in (tokenize.NAME, tokenize.OP)]
    out = []
    for i, t in enumerate(toks):
        nxt = [x.string for x in toks[i + 1:i + 4]]
        prev = toks[i - 1].string if i else ""
        if t.type != tokenize.NAME:
            continue
        if t.string in _MODULES:
            out.append((t.start[0], t.string))
        elif t.string in ("eval", "exec", "__import__", "import_module") and nxt[:1] == ["("]:
            out.append((t.start[0], t.string + "("))
        elif t.string == "yaml" and len(nxt) >= 3 and nxt[0] == "." and nxt[1] in _YAML_LOADS and nxt[2] == "(":
            out.append((t.start[0], "yaml.load("))
        elif t.string in ("shell", "allow_pickle") and nxt[:2] == ["=", "True"] and prev in ("(", ","):
            out.append((t.start[0], t.string + "=True"))
    return out


def test_the_scanner_finds_each_rule_in_planted_code():
    planted = "\n".join([
        "import pickle",                                    # 1
        "from marshal import loads",                        # 2
        "x = eval(text)",                                   # 3
        "exec (code)",                                      # 4
        "data = yaml.load(f, Loader=yaml.Loader)",          # 5
        "subprocess.run(cmd, shell=True)",                  # 6
        "np.load(p, allow_pickle=True)",                    # 7
        "m = importlib.import_module(name)",                # 8
        "m = __import__(name)",                             # 9
        "df.eval('a + b')",                                 # 10
        "import dill as d",                                 # 11
        "yaml.unsafe_load(s)",                              # 12
    ]) + "\n"
    assert scan(planted) == [(1, "pickle"), (2, "marshal"), (3, "eval("), (4, "exec("), (5, "yaml.load("),
                             (6, "shell=True"), (7, "allow_pickle=True"), (8, "import_module("), (9, "__import__("),
                             (10, "eval("), (11, "dill"), (12, "yaml.load(")]


def test_the_scanner_passes_what_is_no_door():
    clean = '''
"""A docstring may say pickle, eval(x) and shell=True."""
# a comment too: pickle.loads(data), yaml.load(f)
import ast, yaml
value = ast.literal_eval(text)
self._eval(x)
data = yaml.safe_load(f)
subprocess.run(cmd, shell=False)
np.load(p, allow_pickle=False)
shell = True
msg = f"no {pickle_free} here"
'''
    assert scan(clean) == []


def test_no_module_in_src_turns_data_into_code():
    found, used = [], set()
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for line, rule in scan(path.read_text(encoding="utf-8")):
            if (rel, rule) in ALLOWED:
                used.add((rel, rule))
            else:
                found.append(f"src/armtrack/{rel}:{line}: {rule}")
    assert found == [], "data must never become code; allow a use only in ALLOWED, with its reason"
    assert set(ALLOWED) - used == set(), "stale allow-list entries"
    assert all(reason.strip() for reason in ALLOWED.values())
