"""The child process an engine job runs in: limits first, then the job, then a result file.

Run as `python -m meshcheck.repair._child PAYLOAD RESULT`. The limits are set before any
engine is imported, so an engine that runs away hits them; a core dump is never written. The
result (or the job's exception, in words) goes to a temporary file renamed into place, so a
child that dies leaves no result at all and the parent knows it crashed. Anything the engines
print (to either stream) goes to the parent's log file, never into the result.
"""

from __future__ import annotations

import importlib
import os
import pickle
import sys


def _limit(memory: int, seconds: float) -> None:
    try:
        import resource
    except ImportError:  # not a Unix: only the parent's wall-clock limit applies
        return

    def cap(kind: int, soft: int, hard: int) -> None:
        _, ceiling = resource.getrlimit(kind)
        if ceiling != resource.RLIM_INFINITY:
            soft, hard = min(soft, ceiling), min(hard, ceiling)
        resource.setrlimit(kind, (soft, hard))

    cap(resource.RLIMIT_CORE, 0, 0)
    if memory > 0:
        cap(resource.RLIMIT_AS, memory, memory)
    if seconds > 0:
        cap(resource.RLIMIT_CPU, int(seconds) + 5, int(seconds) + 10)


def main(payload_path: str, result_path: str) -> int:
    with open(payload_path, "rb") as handle:
        job = pickle.load(handle)
    if "parent" in job:
        from meshcheck.batch.lifetime import die_with_parent

        die_with_parent(int(job["parent"]))  # a killed `fix` takes its engine with it
    _limit(job["memory"], job["timeout"])
    for entry in reversed(job.get("sys_path", [])):
        if entry not in sys.path:
            sys.path.insert(0, entry)
    module_name, _, function_name = job["target"].partition(":")
    try:
        function = getattr(importlib.import_module(module_name), function_name)
        outcome = {"result": function(job["payload"])}
    except MemoryError:
        outcome = {"memory_error": True}
    except BaseException as error:  # the engine said no (or exited): report its words
        outcome = {"error": f"{type(error).__name__}: {error}"[:1000]}
    _write(result_path, outcome)
    return 0


def _write(result_path: str, outcome: dict) -> None:
    """Write the outcome; if even that runs out of memory (a big result under the address-space
    limit), write the small answer that says so — the parent must always learn what happened
    from a result, never from how the process ended (that made the code depend on timing)."""
    temp = result_path + ".part"
    written = True
    try:
        with open(temp, "wb") as handle:
            pickle.dump(outcome, handle, protocol=pickle.HIGHEST_PROTOCOL)
    except MemoryError:
        written = False
    if not written:
        with open(temp, "wb") as handle:
            pickle.dump({"memory_error": True}, handle, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(temp, result_path)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
