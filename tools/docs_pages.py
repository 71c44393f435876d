"""The generated pages of the documentation site (a MkDocs hook, see mkdocs.yml).

``mkdocs build`` calls :func:`on_files`, which adds these pages to the site from their source;
they are built, never committed:

* ``reference/api/*.md``: the API reference, one page per module of :data:`API_MODULES`, each a
  mkdocstrings ``:::`` block (the docstrings are rendered by mkdocstrings-python); the top-level
  page lists ``uvms.__all__``. A public name of those modules without a docstring is a warning,
  so ``mkdocs build --strict`` fails on it.
* ``reference/cli.md``: every ``uvms`` subcommand, its usage and its arguments, read from the
  argparse parser (``uvms.cli.build_parser``).
* ``changelog.md``: the repository's CHANGELOG.md, as it is.
* ``reference/scenario-keys.md`` and ``reference/model-file-keys.md``: the keys of a scenario file
  and of a model file, read from the pydantic models (types, defaults, bounds, descriptions).

``python tools/docs_pages.py OUT`` writes the same pages into the folder ``OUT`` (to read them
without building the site).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import inspect
import logging
import re
import sys
import types
import typing
from pathlib import Path

log = logging.getLogger("mkdocs.plugins.uvms")

# the modules of the API reference, in the order of the navigation: (module, one-line summary).
# A module that does not exist in this checkout is left out (the first of a tuple that does is used).
API_MODULES: list[tuple[tuple[str, ...], str]] = [
    (("uvms.model",), "Model files, the frozen model and its variants"),
    (("uvms.dynamics.api",), "Rigid-body and hydrodynamic algorithms: f(model, data, q, ...)"),
    (("uvms.episode",), "The episode core: physics, task, episode, result"),
    (("uvms.sim",), "The simulator, contacts, the thruster lag and the run result"),
    (("uvms.scenario.config",), "The scenario: every key of a run, validated"),
    (("uvms.scenario.runs",), "A scenario built and run: plant, estimate, task, physics, controller"),
    (("uvms.scenario.push",), "The paper's reach-and-push as an episode task"),
    (("uvms.scenario.metrics",), "A run's metrics and its verdict"),
    (("uvms.scenario.feasibility",), "The largest force a strategy can hold at a goal, before simulating"),
    (("uvms.experiments.tune",), "Gain tuning with Optuna: specification, objective, study (uvms tune)"),
    (("uvms.control.task",), "The contact task the controllers are given"),
    (("uvms.control.coupled",), "The coupled strategy (operational-space sliding-mode control)"),
    (("uvms.control.decoupled",), "The decoupled strategy (PILIM vehicle, arm sliding-mode control)"),
    (("uvms.control.gains",), "Controller gains and how they are sized from the model"),
    (("uvms.control.trajectory",), "The cycloid trajectory"),
    (("uvms.control.allocation",), "Thrusters: geometry, allocation and response"),
    (("uvms.control.capacity",), "Force capacity: the largest force a UVMS can hold"),
    (("uvms.sensing",), "Sensors on the plant, navigation for the controller"),
    (("uvms.envs",), "Gymnasium environments"),
    (("uvms.policies",), "The paper's strategies as policies of the environments"),
    (("uvms.rotations",), "Rotations: quaternions, roll-pitch-yaw, matrices"),
    (("uvms.errors",), "The errors uvms raises"),
]

_OPTIONS = "    options:\n      show_root_heading: false\n      show_source: false\n"


def _exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def api_modules() -> list[tuple[str, str]]:
    """The modules of the API reference present in this checkout: ``(module, summary)``."""
    out = []
    for names, summary in API_MODULES:
        found = next((n for n in names if _exists(n)), None)
        if found is not None:
            out.append((found, summary))
    return out


def _public(module: types.ModuleType) -> list[str]:
    names = getattr(module, "__all__", None)
    if names is None:
        names = [
            n
            for n, v in vars(module).items()
            if not n.startswith("_")
            and (inspect.isclass(v) or inspect.isfunction(v))
            and v.__module__ == module.__name__
        ]
    return list(names)


def missing_docstrings() -> list[str]:
    """The public names of the API reference (``uvms.__all__`` and the modules' public names)
    that have no docstring of their own (a class's, a function's), sorted."""
    import uvms

    missing = set()
    mods = [("uvms", uvms)] + [(m, importlib.import_module(m)) for m, _ in api_modules()]
    for _, mod in mods:
        for name in _public(mod):
            obj = getattr(mod, name)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and not (obj.__doc__ or "").strip():
                missing.add(f"{obj.__module__}.{obj.__qualname__}")
    return sorted(missing)


def _summary(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return _cell(doc.split("\n\n")[0])


def api_pages() -> dict[str, str]:
    """``path -> markdown`` of the API reference: a page per module, and the top-level names
    linked to the module page that documents each (or documented on the top-level page)."""
    import uvms

    mods = [(m, importlib.import_module(m)) for m, _ in api_modules()]
    pages = {}
    rows, blocks = ["| name | what it is |", "|---|---|"], []
    for name in uvms.__all__:
        obj = getattr(uvms, name)
        home = next((m for m, mod in mods if name in _public(mod) and getattr(mod, name) is obj), None)
        if home is not None:
            rows.append(f"| [`uvms.{name}`]({home}.md#{home}.{name}) | {_summary(obj)} |")
        else:
            where = f"{obj.__module__}.{obj.__qualname__}"
            rows.append(f"| [`uvms.{name}`](#{where}) | {_summary(obj)} |")
            blocks.append(f"::: {where}\n    options:\n      show_root_heading: true\n      show_source: false\n")
    pages["reference/api/index.md"] = (
        "# API reference\n\n"
        "Generated from the docstrings. The modules of the library have a page each:\n\n"
        + "".join(f"* [`{m}`]({m}.md): {s}\n" for m, s in api_modules())
        + "\n## The top-level names\n\n`import uvms` gives these names (each imported on first use):\n\n"
        + "\n".join(rows)
        + "\n\n"
        + "\n".join(blocks)
    )
    for mod, summary in api_modules():
        pages[f"reference/api/{mod}.md"] = f"# `{mod}`\n\n{summary}.\n\n::: {mod}\n{_OPTIONS}"
    return pages


# ------------------------------------------------------------------------------------------ the CLI

_ROLE = re.compile(r":(?:func|class|meth|data|mod|attr|exc):`~?([^`]+)`")


def _cell(text: str) -> str:
    """``text`` on one line of a Markdown table (Sphinx roles as code)."""
    return _ROLE.sub(r"`\1`", " ".join(str(text).split())).replace("|", "\\|")


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    params = {k: v for k, v in vars(action).items() if v is not argparse.SUPPRESS}
    params["prog"] = parser.prog
    for k in ("choices",):
        if params.get(k) is not None:
            params[k] = ", ".join(map(str, params[k]))
    try:
        return action.help % params
    except (KeyError, TypeError, ValueError):
        return action.help


def _arg_name(action: argparse.Action) -> str:
    if action.option_strings:
        names = ", ".join(f"`{s}`" for s in action.option_strings)
        if action.nargs == 0:
            return names
        metavar = action.metavar or (
            ("{" + ",".join(map(str, action.choices)) + "}") if action.choices else action.dest.upper()
        )
        if isinstance(metavar, tuple):
            metavar = " ".join(metavar)
        return f"{names} `{metavar}`"
    metavar = action.metavar or action.dest
    return f"`{metavar if not isinstance(metavar, tuple) else ' '.join(metavar)}`"


def _default(action: argparse.Action) -> str:
    if action.option_strings and action.nargs == 0 or action.default in (None, argparse.SUPPRESS):
        return ""
    d = action.default
    return f"`{' '.join(map(str, d)) if isinstance(d, (list, tuple)) else d}`"


def cli_page() -> str:
    """The command-line reference: every subcommand of ``uvms`` with its usage and arguments."""
    from uvms.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = [
        "# Command-line reference\n",
        "Generated from the argparse parser of `uvms` (`uvms.cli.build_parser`). Every subcommand "
        "also prints this with `uvms COMMAND --help`. A usage error is one line on stderr, "
        "`uvms: error: ...`, with exit status 2; an interrupt exits with 130 "
        "([conventions](../conventions.md)).\n",
        "```\n" + parser.format_usage().strip() + "\n```\n",
        "| command | what it does |",
        "|---|---|",
    ]
    helps = {a.dest: a.help for a in sub._choices_actions}
    for name in sub.choices:
        out.append(f"| [`uvms {name}`](#uvms-{name}) | {_cell(helps.get(name) or '')} |")
    out.append("")
    for name, p in sub.choices.items():
        out.append(f"## uvms {name}\n")
        if p.description:
            out.append(_cell(p.description) + "\n")
        out.append("```\n" + p.format_usage().strip() + "\n```\n")
        rows = [a for a in p._actions if not isinstance(a, argparse._HelpAction) and a.help != argparse.SUPPRESS]
        if rows:
            out += ["| argument | default | meaning |", "|---|---|---|"]
            for a in rows:
                choices = (
                    f" One of {', '.join(f'`{c}`' for c in a.choices)}."
                    if a.choices and not a.metavar and a.option_strings == []
                    else ""
                )
                out.append(f"| {_arg_name(a)} | {_default(a)} | {_cell(_help(p, a))}{choices} |")
            out.append("")
        if p.epilog:
            out.append(_cell(p.epilog) + "\n")
    return "\n".join(out)


# ------------------------------------------------------------------------------- configuration keys


def _type_name(t) -> str:
    origin = typing.get_origin(t)
    if t is type(None):
        return "null"
    if origin is typing.Literal:
        return " \\| ".join(f"`{a!r}`".replace("'", '"') for a in typing.get_args(t))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(t))
    if origin is not None:
        args = typing.get_args(t)
        base = getattr(origin, "__name__", str(origin))
        if base == "tuple":
            if len(args) == 2 and args[1] is Ellipsis:
                return f"list of {_type_name(args[0])}"
            return (
                f"list of {len(args)} {_type_name(args[0])}"
                if len(set(args)) == 1
                else "[" + ", ".join(_type_name(a) for a in args) + "]"
            )
        if base == "dict":
            return f"map {_type_name(args[0])} -> {_type_name(args[1])}"
        if base == "list":
            return f"list of {_type_name(args[0])}"
        return base
    if inspect.isclass(t) and hasattr(t, "model_fields"):
        meta = getattr(t, "__pydantic_generic_metadata__", None) or {}
        if meta.get("origin") is not None and meta["origin"].__name__ == "Sourced":
            return f"{{value: {_type_name(meta['args'][0])}, source: str}}"
        return f"[{t.__name__}](#{t.__name__.lower()})"
    return getattr(t, "__name__", str(t)).replace("Vec3", "list of 3 float")


def _models_in(t, seen: list):
    """The pydantic models a type refers to (depth first, each once)."""
    if inspect.isclass(t) and hasattr(t, "model_fields"):
        meta = getattr(t, "__pydantic_generic_metadata__", None) or {}
        if meta.get("origin") is not None:
            for a in meta["args"]:
                _models_in(a, seen)
            return
        if t in seen:
            return
        seen.append(t)
        for f in t.model_fields.values():
            _models_in(f.annotation, seen)
        return
    for a in typing.get_args(t):
        _models_in(a, seen)


def _bounds(field) -> str:
    out = []
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="), ("min_length", "length >=")):
            v = getattr(m, attr, None)
            if v is not None:
                out.append(f"{sym} {v}")
    return ", ".join(out)


def _field_default(field) -> str:
    from pydantic import BaseModel
    from pydantic_core import PydanticUndefined

    if field.is_required():
        return "required"
    if field.default_factory is not None:
        return f"`{field.default_factory()}`"
    if field.default is PydanticUndefined:
        return ""
    d = field.default
    if isinstance(d, BaseModel):
        return f"see [{type(d).__name__}](#{type(d).__name__.lower()})"
    return "`null`" if d is None else f"`{list(d) if isinstance(d, tuple) else d}`"


def _doc(cls) -> str:
    # the class's own docstring (pydantic's BaseModel has one; a model without its own inherits it)
    return inspect.cleandoc(cls.__dict__.get("__doc__") or "")


def keys_page(root, title: str, intro: str) -> str:
    """The keys of the pydantic model ``root`` and of every model it holds, one table each."""
    models: list = []
    _models_in(root, models)
    out = [f"# {title}\n", intro + "\n"]
    for m in models:
        out.append(f"## {m.__name__}\n")
        if _doc(m):
            out.append(_doc(m) + "\n")
        out += ["| key | type | default | bounds | meaning |", "|---|---|---|---|---|"]
        for name, f in m.model_fields.items():
            key = f.alias or name
            out.append(
                f"| `{key}` | {_type_name(f.annotation)} | {_field_default(f)} | {_bounds(f)} "
                f"| {_cell(f.description or '')} |"
            )
        out.append("")
    return "\n".join(out)


def _scenario_module():
    return importlib.import_module("uvms.scenario.config")


def config_pages() -> dict[str, str]:
    """``path -> markdown`` of the scenario keys and the model-file keys."""
    from uvms.model.schema import ModelFile

    scenario = _scenario_module()
    return {
        "reference/scenario-keys.md": keys_page(
            scenario.ScenarioConfig,
            "Scenario keys",
            f"Generated from `{scenario.__name__}.ScenarioConfig`. A scenario file (`uvms run --config "
            "FILE.yaml`, a sweep's base) holds these keys; an unknown key is an error. The "
            "[scenario guide](../scenario.md) explains them.",
        ),
        "reference/model-file-keys.md": keys_page(
            ModelFile,
            "Model-file keys",
            "Generated from `uvms.model.schema.ModelFile`. A model file (YAML) holds these keys; an "
            "unknown key is an error. A type written `{value: ..., source: str}` is a physical value "
            "with the place it comes from. The [model-file guide](../model-files.md) explains them.",
        ),
    }


def all_pages() -> dict[str, str]:
    """Every generated page: ``path (relative to docs/) -> markdown``."""
    return {**api_pages(), "reference/cli.md": cli_page(), **config_pages()}


# ------------------------------------------------------------------------------------ the MkDocs hook


def on_config(config):
    """The navigation's API entry (``reference/api/index.md``) becomes the API section: the
    overview and one page per module of :func:`api_modules`."""
    src = Path(config["config_file_path"]).parent / "src"
    if str(src) not in sys.path:
        sys.path.insert(0, str(src))

    def expand(items):
        for i, item in enumerate(items):
            if isinstance(item, dict):
                ((title, value),) = item.items()
                if value == "reference/api/index.md":
                    items[i] = {title: [{"Overview": value}] + [{m: f"reference/api/{m}.md"} for m, _ in api_modules()]}
                elif isinstance(value, list):
                    expand(value)

    expand(config["nav"] or [])
    return config


def on_files(files, config):
    """Add the generated pages to the site; warn about public API without a docstring."""
    from mkdocs.structure.files import File

    src = Path(config["config_file_path"]).parent / "src"
    if str(src) not in sys.path:
        sys.path.insert(0, str(src))
    for name in missing_docstrings():
        log.warning(f"no docstring: {name}")
    for path, text in all_pages().items():
        files.append(File.generated(config, path, content=text))
    # the history lives in the repository's CHANGELOG.md; the site shows it as it is
    changelog = Path(config["config_file_path"]).parent / "CHANGELOG.md"
    files.append(File.generated(config, "changelog.md", content=changelog.read_text()))
    return files


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python tools/docs_pages.py OUT")
    out = Path(sys.argv[1])
    for path, text in all_pages().items():
        (out / path).parent.mkdir(parents=True, exist_ok=True)
        (out / path).write_text(text)
