"""One model's conformance run in a process of its own: ``python -m cdadt.conformance._worker MODEL``.

The model is checked at its defaults, or as ``--option NAME=VALUE`` configures it (``cdadt
check`` starts one worker per CHECK_OPTIONS variant so), or, with ``--case FILE``, as the case
configures it on the wings its mission flies (the mission's progress as ``progress`` events); a
``configuration`` event names the options first. The run works in an empty directory of its
own. ``--list`` records carry each model's ``check_options``.

``cdadt check`` starts one of these per model, so a model that crashes native code (a signal,
``os._exit``) takes down only this process. Progress and results go to the parent as JSON lines
on the original standard output; the model's own prints, Fortran's included, are sent to
standard error by redirecting file descriptor 1, so they cannot corrupt that stream.

``--list`` prints the installed models instead (optionally of one entry point only).

``cdadt check`` gives the worker a temporary directory of its own (``TMPDIR``, named by
``--scratch``) and removes it when the worker has ended, however it ended; if the parent is gone
first, the worker removes it on its way out.

SIGINT and SIGTERM stop the worker after it has unwound (:mod:`cdadt._interrupts`), so a model's
cleanup runs. When a model's worker has a pipe for standard input, as ``cdadt check`` gives it, its end means the parent
is gone, however it died: the worker then stops as if sent SIGTERM.
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import os
import shutil
import signal
import stat
import sys
import threading
from importlib import metadata
from typing import IO, Any

from cdadt._interrupts import StopState, Terminated, exit_status, stop_on_signals
from cdadt.conformance._protocol import protocol_stream

__all__ = ["main"]


def _entry_points(value: str | None) -> list[metadata.EntryPoint] | None:
    if value is None:
        return None
    return [ep for ep in metadata.entry_points(group="cdadt") if ep.value == value]


def _emit(stream: IO[str], event: str, **fields: Any) -> None:
    stream.write(json.dumps({"event": event, **fields}) + "\n")
    stream.flush()


def _list(stream: IO[str], entry_point: str | None) -> int:
    from cdadt.conformance.variant_checks import declared_variants, variant_problems
    from cdadt.plugins import installed_models

    records = []
    for record in installed_models(_entry_points(entry_point)):
        entry = record.as_dict()
        entry["entry_point_value"] = record.entry_point.split(" = ", 1)[-1]
        entry["entry_point"] = record.entry_point
        model = record.model_class
        # The configurations cdadt check also checks (malformed ones are check option_variants' to report).
        usable = model is not None and not variant_problems(model)
        entry["check_options"] = [_json_options(v) for v in declared_variants(model)] if usable else []
        records.append(entry)
    _emit(stream, "models", models=records)
    return 0


def _configurations(
    model_name: str, entry_point: str | None, options: list[str], case: str | None, stream: IO[str]
) -> list[tuple[Any, dict[str, Any], Any]]:
    """Return what to check: ``(model class, its options as given, its own panel or None)``.

    With a case, the model as the case configures it on the wings its mission flies; with
    ``options``, the model so configured; else the model at its defaults. (``cdadt check`` starts
    a worker of its own for each of a model's CHECK_OPTIONS.)
    """
    if case is not None:
        from cdadt.conformance.case_panel import fly_case, load_check_case

        flown = fly_case(
            load_check_case(case, model_name or None, options), lambda line: _emit(stream, "progress", line=line)
        )
        return [(flown.model, {}, flown.wings)]
    from cdadt.cases import parse_setting
    from cdadt.plugins import get_model

    model = get_model(model_name, _entry_points(entry_point))
    if options:
        given = dict(_option(text, parse_setting) for text in options)
        return [(model.configured(**given), given, None)]
    return [(model, {}, None)]


def _option(text: str, parse: Any) -> tuple[str, Any]:
    path, value = parse(text)
    if len(path) != 1:
        raise ValueError(f"--option expects NAME=VALUE with one option name, got {text!r}")
    return path[0], value


def _json_options(options: dict[str, Any]) -> dict[str, Any]:
    return {name: list(value) if isinstance(value, tuple) else value for name, value in options.items()}


def _run(
    stream: IO[str],
    model_name: str,
    entry_point: str | None,
    only: list[str] | None = None,
    options: list[str] | None = None,
    case: str | None = None,
) -> int:
    from cdadt.conformance.runner import run_check
    from cdadt.conformance.sandbox_checks import empty_working_directory
    from cdadt.conformance.subject import checked_model
    from cdadt.conformance.suite import all_checks, check_id, checks_named
    from cdadt.conformance.variant_checks import variant_label

    case = None if case is None else os.path.abspath(case)
    # The run works in an empty directory of its own (anything a model leaves there is lost,
    # never the user's); the import path keeps pointing where it did.
    sys.path[:] = [os.path.abspath(entry) if entry else os.getcwd() for entry in sys.path]
    with empty_working_directory():
        try:
            configurations = _configurations(model_name, entry_point, list(options or []), case, stream)
        except Exception as exc:  # reported to the parent as this model's failure
            _emit(stream, "load_error", message=f"{type(exc).__name__}: {exc}")
            return 1
        for model, given, wings in configurations:
            _emit(stream, "configuration", options=_json_options(given), label=variant_label(given))
            subject = checked_model(model, wings)
            for check in all_checks() if only is None else checks_named(only):
                _emit(stream, "start", check=check_id(check))
                _emit(stream, "result", **run_check(subject, check).as_dict())
    _emit(stream, "done")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the worker; the exit status is 0 when it reached the end, whatever the checks found."""
    parser = argparse.ArgumentParser(prog="python -m cdadt.conformance._worker")
    parser.add_argument("model", nargs="?", help="model_name to check")
    parser.add_argument("--list", action="store_true", help="print the installed models instead")
    parser.add_argument("--entry-point", help="load only the entry point with this value (module path)")
    parser.add_argument("--only", nargs="+", metavar="ID", help="run only these checks (ids), in suite order")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE", help="check so configured")
    parser.add_argument("--case", help="check the model as this case configures it, where its mission flies")
    parser.add_argument(
        "--scratch", help="the temporary directory cdadt check made for this run; removed here if cdadt check is gone"
    )
    args = parser.parse_args(argv)
    if not args.list and not args.model and not args.case:
        parser.error("give a model name, --case or --list")
    faulthandler.enable()  # a native crash leaves its Python traceback on stderr for the report
    stream = protocol_stream()
    parent_gone = threading.Event()
    with stop_on_signals(label="cdadt check worker") as stop:
        if not args.list and stat.S_ISFIFO(os.fstat(0).st_mode):
            threading.Thread(target=_stop_when_parent_goes, args=(stop, parent_gone), daemon=True).start()
        try:
            if args.list:
                return _list(stream, args.entry_point)
            return _run(stream, args.model, args.entry_point, args.only, args.option, args.case)
        except (KeyboardInterrupt, Terminated) as exc:
            return exit_status(getattr(exc, "signum", signal.SIGINT))
        finally:
            if args.scratch and parent_gone.is_set():
                # cdadt check made it and would remove it once this process ended; it went first.
                shutil.rmtree(args.scratch, ignore_errors=True)


def _stop_when_parent_goes(stop: StopState, parent_gone: threading.Event) -> None:
    """Block on standard input, a pipe the parent never writes to; at its end, stop this process."""
    while os.read(0, 4096):
        pass
    parent_gone.set()
    stop.request_stop(signal.SIGTERM)


if __name__ == "__main__":
    sys.exit(main())
