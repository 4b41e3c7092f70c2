"""Parameter studies and ensembles over one base case.

A study is a base case, a list of variants (each a dict of JSON path ->
value applied with Case.set), and the outputs to gather from each member's
series.  Members run one libsphsoil simulation each, in worker processes:
on a local process pool by default, or on a Dask distributed cluster given
its scheduler address (or a distributed.Client).  Scheduling is the pool's
or Dask's; this module only builds the tasks and gathers their records.

    from sphsoil import study
    variants = study.one_at_a_time({"materials[0].friction_angle": [20, 25, 30]})
    s = study.Study("cases/compression_case1.json", variants,
                    outputs={"peak": ("axial_stress", "max")},
                    results_dir="phi_study")
    table = s.run()                      # local pool, one worker per core
    table = s.run(scheduler="tcp://scheduler:8786")   # on Dask

With a results_dir every member leaves one JSON record there
(members/<id>.json) as soon as it ends, and a later run() of the same study
skips the members already done.  Members that fail validation ("invalid"),
blow up ("unstable") or fail otherwise ("error": an I/O error, a lost
worker) are recorded with the library's message; "error" members are run
again on resume, the others are not (they would fail the same way).

Worker processes are started with "spawn": GNU OpenMP is not fork-safe
after a parallel region, so a pool forked from a process that ran a
simulation could hang.  Scripts that run a study must therefore guard their
top level with ``if __name__ == "__main__":``.
"""

import concurrent.futures
import csv
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import socket
import tempfile
import time

import numpy as np

from .case import Case
from .errors import CaseError, SphsoilError, UnstableError
from .simulation import Simulation

#: statuses of a member record; DONE ones are not run again on resume
STATUSES = ("ok", "unstable", "invalid", "error")
DONE = ("ok", "unstable", "invalid")

# -- variants ---------------------------------------------------------------


def _plain(value):
    """A JSON-able, exactly reproducible value (numpy scalars to Python)."""
    if isinstance(value, (np.generic,)):
        return value.item()
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    return value


def one_at_a_time(changes):
    """One variant per value, each changing one key from the base case:
    {"materials[0].friction_angle": [25, 35], "materials[0].cohesion": [8e3]}
    gives three variants."""
    return [{path: _plain(v)} for path, values in changes.items() for v in values]


def grid(axes):
    """Every combination of the values of each key (the first key varies
    slowest)."""
    paths = list(axes)
    return [
        {p: _plain(v) for p, v in zip(paths, combo)}
        for combo in itertools.product(*(axes[p] for p in paths))
    ]


_DRAWS = {
    "uniform": lambda rng, a, b, n: rng.uniform(a, b, n),
    "normal": lambda rng, mean, sd, n: rng.normal(mean, sd, n),
    "lognormal": lambda rng, mu, sigma, n: rng.lognormal(mu, sigma, n),
    "choice": lambda rng, values, n: rng.choice(np.asarray(values), n),
}


def random_draws(distributions, n, seed):
    """n variants with each key drawn independently: {"path": ("uniform", lo,
    hi) | ("normal", mean, sd) | ("lognormal", mu, sigma) | ("choice",
    [values])}.  numpy's default_rng(seed), keys drawn in the order given:
    the same seed gives the same variants."""
    rng = np.random.default_rng(seed)
    columns = {}
    for path, spec in distributions.items():
        kind, *args = spec
        if kind not in _DRAWS:
            raise ValueError(f"{path}: unknown distribution {kind!r} (one of {', '.join(_DRAWS)})")
        columns[path] = _DRAWS[kind](rng, *args, int(n))
    return [{p: _plain(columns[p][i]) for p in columns} for i in range(int(n))]


def member_id(variant):
    """The key of a member: a hash of its variant (paths and values), so that
    a resumed study recognises members whatever their order."""
    def norm(v):  # 30 and 30.0 set the same case
        if isinstance(v, list):
            return [norm(x) for x in v]
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v

    plain = {k: norm(v) for k, v in _plain(variant).items()}
    text = json.dumps(plain, sort_keys=True, separators=(",", ":"))
    return "m" + hashlib.sha256(text.encode()).hexdigest()[:12]


# -- outputs ----------------------------------------------------------------

_REDUCTIONS = {
    "max": np.max,
    "min": np.min,
    "first": lambda a: a[0],
    "last": lambda a: a[-1],
    "mean": np.mean,
    "absmax": lambda a: np.max(np.abs(a)),
}


# ("axial_displacement", "at_max_of:axial_stress"): the value of one series
# where another is largest (e.g. the platen travel at the peak stress)
_AT = "at_max_of:"


def _output_spec(spec):
    """(series, reduction) | "series:reduction" | callable(series dict) ->
    float, normalised to a tuple or the callable."""
    if callable(spec):
        return spec
    if isinstance(spec, str):
        spec = tuple(spec.split(":", 1)) if ":" in spec else (spec, "last")
    series, how = spec
    if not (how in _REDUCTIONS or (how.startswith(_AT) and len(how) > len(_AT))):
        raise ValueError(f"output {spec}: unknown reduction {how!r} (one of "
                         f"{', '.join(_REDUCTIONS)}, {_AT}OTHER_SERIES)")
    return (str(series), str(how))


def _describe_output(spec):
    if callable(spec):
        return f"{getattr(spec, '__module__', '?')}.{getattr(spec, '__qualname__', repr(spec))}"
    return list(spec)


def _gather_values(sim, outputs):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = sim.series(name)
        return cache[name]

    values = {}
    for key, spec in outputs.items():
        if callable(spec):
            values[key] = float(spec(_LazySeries(get)))
        else:
            a, how = get(spec[0]), spec[1]
            if not a.size:
                values[key] = math.nan
            elif how.startswith(_AT):
                values[key] = float(a[int(np.argmax(get(how[len(_AT):])))])
            else:
                values[key] = float(_REDUCTIONS[how](a))
    return values


class _LazySeries(dict):
    """The series of a member by name, read from the library on first use."""

    def __init__(self, get):
        super().__init__()
        self._get = get

    def __missing__(self, name):
        v = self[name] = self._get(name)
        return v


# -- one member (runs in a worker process) ------------------------------------


def run_member(task):
    """Run one member and return its record (a JSON-able dict; result file
    contents under "_files" when asked to send them back).  Never raises for
    a failure of the member: that is what the record's status says."""
    t0 = time.perf_counter()
    rec = {
        "id": task["id"],
        "index": task["index"],
        "variant": task["variant"],
        "status": "error",
        "message": "",
        "values": {},
        "series": {},
        "steps": 0,
        "simulated_time": 0.0,
        "wall_seconds": 0.0,
        "result_file": None,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    json_text, base_dir, base_sets = task["case"]
    try:
        case = Case.from_recipe(json_text, base_dir,
                                list(base_sets) + list(task["variant"].items()))
    except CaseError as e:
        rec.update(status="invalid", message=str(e), errors=[list(x) for x in e.errors])
        rec["wall_seconds"] = time.perf_counter() - t0
        return rec
    except (SphsoilError, TypeError) as e:
        rec.update(status="invalid", message=str(e))
        rec["wall_seconds"] = time.perf_counter() - t0
        return rec
    out_path, tmpdir = task.get("result_path"), None
    if out_path is None and task.get("send_files"):
        tmpdir = tempfile.mkdtemp(prefix="sphsoil-member-")
        out_path = os.path.join(tmpdir, task["id"] + ".h5")
    try:
        with Simulation(case, threads=task.get("threads", 1), output=out_path) as sim:
            case.close()
            try:
                sim.run()
                rec["status"], rec["message"] = "ok", sim.stop_reason
            except UnstableError as e:
                rec["status"], rec["message"] = "unstable", str(e)
            rec["steps"], rec["simulated_time"] = sim.step, sim.time
            try:
                rec["values"] = _gather_values(sim, task["outputs"])
                rec["series"] = {n: sim.series(n).tolist() for n in task.get("keep_series", ())}
            except SphsoilError as e:
                rec["status"], rec["message"] = "error", f"gathering the outputs: {e}"
            if out_path is not None:
                sim.close_output()
        if out_path is not None:
            rec["result_file"] = os.path.basename(out_path)
            if tmpdir is not None:
                rec["_files"] = {}
                for name in sorted(os.listdir(tmpdir)):
                    with open(os.path.join(tmpdir, name), "rb") as f:
                        rec["_files"][name] = f.read()
    except Exception as e:  # the member failed; the study goes on
        rec["status"], rec["message"] = "error", f"{type(e).__name__}: {e}"
    finally:
        if tmpdir is not None:
            for name in os.listdir(tmpdir):
                os.remove(os.path.join(tmpdir, name))
            os.rmdir(tmpdir)
    rec["wall_seconds"] = time.perf_counter() - t0
    return rec


# -- the study ------------------------------------------------------------------


def _case_recipe(case):
    """(json_text, base_dir, [(path, value), ...]) of the base case: a Case
    keeps the Case.set calls made on it, which every member repeats before
    its own."""
    if isinstance(case, Case):
        text, base_dir, sets = case.recipe()
        return text, base_dir, [(p, _plain(v)) for p, v in sets]
    if isinstance(case, dict):
        return json.dumps(case), None, []
    path = os.fspath(case)
    with open(path, encoding="utf-8") as f:
        return f.read(), os.path.dirname(os.path.abspath(path)), []


def _write_json(path, obj):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(obj, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


class Study:
    """A base case (Case, dict or path), its variants, and what to gather.

    outputs: {column: (series, reduction)} with reduction one of max min
      first last mean absmax, or "at_max_of:OTHER" (the value where series
      OTHER is largest); "series:reduction" is the same; or {column:
      callable(series_by_name) -> float} (a top-level function, so that
      worker processes can import it).
    keep_series: series stored whole in each record (as lists).
    results_dir: where records (and result files) go; makes run() resumable.
    keep_files: also keep each member's HDF5 result (and XDMF sidecar) in
      results_dir/files/; from Dask workers the files are sent back.
    threads: OpenMP threads per member (default 1: one member per core).
    """

    def __init__(self, case, variants, outputs, results_dir=None, keep_series=(),
                 keep_files=False, threads=1):
        self.case = _case_recipe(case)
        self.variants = [{str(k): _plain(v) for k, v in var.items()} for var in variants]
        self.ids = [member_id(v) for v in self.variants]
        if len(set(self.ids)) != len(self.ids):
            dup = next(v for v, i in zip(self.variants, self.ids) if self.ids.count(i) > 1)
            raise ValueError(f"the variant {dup} is given more than once")
        self.outputs = {str(k): _output_spec(v) for k, v in outputs.items()}
        self.keep_series = list(keep_series)
        self.results_dir = os.fspath(results_dir) if results_dir is not None else None
        self.keep_files = bool(keep_files)
        if self.keep_files and self.results_dir is None:
            raise ValueError("keep_files needs a results_dir")
        self.threads = int(threads)

    # -- the results directory ---------------------------------------------
    def _manifest(self):
        return {
            "format": "sphsoil-study-1",
            "case": self.case[0],
            "base_dir": self.case[1],
            "base_changes": [list(x) for x in self.case[2]],
            "outputs": {k: _describe_output(v) for k, v in self.outputs.items()},
            "keep_series": self.keep_series,
        }

    def _open_dir(self):
        d = self.results_dir
        os.makedirs(os.path.join(d, "members"), exist_ok=True)
        if self.keep_files:
            os.makedirs(os.path.join(d, "files"), exist_ok=True)
        mpath = os.path.join(d, "study.json")
        manifest = self._manifest()
        if os.path.exists(mpath):
            with open(mpath, encoding="utf-8") as f:
                old = json.load(f)
            old.pop("members", None)
            if old != manifest:
                raise ValueError(
                    f"{d} holds the records of another study (base case or outputs differ): "
                    "use another results_dir"
                )
        manifest["members"] = [{"id": i, "variant": v} for i, v in zip(self.ids, self.variants)]
        _write_json(mpath, manifest)

    def _record_path(self, mid):
        return os.path.join(self.results_dir, "members", mid + ".json")

    def load_records(self):
        """{id: record} of the members recorded in results_dir."""
        out = {}
        if self.results_dir is None:
            return out
        for mid in self.ids:
            p = self._record_path(mid)
            if os.path.exists(p):
                with open(p, encoding="utf-8") as f:
                    out[mid] = json.load(f)
        return out

    def _store(self, rec):
        files = rec.pop("_files", None)
        if self.results_dir is None:
            return rec
        if files:
            for name, data in files.items():
                with open(os.path.join(self.results_dir, "files", name), "wb") as f:
                    f.write(data)
        _write_json(self._record_path(rec["id"]), rec)
        return rec

    def _tasks(self, todo, send_files):
        for idx in todo:
            mid = self.ids[idx]
            result_path = None
            if self.keep_files and not send_files:
                result_path = os.path.abspath(os.path.join(self.results_dir, "files", mid + ".h5"))
            yield {
                "id": mid,
                "index": idx,
                "variant": self.variants[idx],
                "case": self.case,
                "outputs": self.outputs,
                "keep_series": self.keep_series,
                "threads": self.threads,
                "result_path": result_path,
                "send_files": self.keep_files and send_files,
            }

    # -- running --------------------------------------------------------------------
    def run(self, scheduler=None, client=None, max_workers=None, resume=True, on_record=None,
            mp_context="spawn", shared_filesystem=False):
        """Run the members not yet done and return a StudyTable of all.

        Local process pool (default): max_workers processes (default: the
        usable cores / threads).  Dask: scheduler="tcp://host:port" (a
        Client is opened and closed here) or client=an existing
        distributed.Client; result files are sent back to this process
        unless shared_filesystem=True (then workers write them to
        results_dir directly).  on_record(record) is called as each member
        ends.
        """
        t0 = time.perf_counter()
        done = {}
        if self.results_dir is not None:
            self._open_dir()
            if resume:
                done = {k: r for k, r in self.load_records().items() if r.get("status") in DONE}
        todo = [i for i, mid in enumerate(self.ids) if mid not in done]
        records = dict(done)

        def finish(rec):
            rec = self._store(rec)
            records[rec["id"]] = rec
            if on_record is not None:
                on_record(rec)

        if todo:
            if scheduler is not None or client is not None:
                self._run_dask(todo, scheduler, client, finish, shared_filesystem)
            else:
                self._run_local(todo, max_workers, finish, mp_context)
        return StudyTable(
            self, [records[mid] for mid in self.ids], ran=[self.ids[i] for i in todo],
            wall_seconds=time.perf_counter() - t0,
        )

    def _lost(self, task, exc):
        return {
            "id": task["id"], "index": task["index"], "variant": task["variant"],
            "status": "error", "message": f"the worker failed: {type(exc).__name__}: {exc}",
            "values": {}, "series": {}, "steps": 0, "simulated_time": 0.0,
            "wall_seconds": 0.0, "result_file": None, "worker": "",
        }

    def _run_local(self, todo, max_workers, finish, mp_context):
        if max_workers is None:
            cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
            max_workers = max(1, (cores or 1) // self.threads)
        ctx = multiprocessing.get_context(mp_context)
        tasks = list(self._tasks(todo, send_files=False))
        with concurrent.futures.ProcessPoolExecutor(max_workers=min(max_workers, len(tasks)),
                                                    mp_context=ctx) as pool:
            futures = {pool.submit(run_member, t): t for t in tasks}
            for fut in concurrent.futures.as_completed(futures):
                try:
                    rec = fut.result()
                except Exception as e:  # a worker died (BrokenProcessPool, ...)
                    rec = self._lost(futures[fut], e)
                finish(rec)

    def _run_dask(self, todo, scheduler, client, finish, shared_filesystem):
        import distributed  # python3-distributed; only needed here

        own = client is None
        if own:
            client = distributed.Client(scheduler)
        try:
            tasks = list(self._tasks(todo, send_files=not shared_filesystem))
            futures = {}
            for t in tasks:
                f = client.submit(run_member, t, key=f"sphsoil-{t['id']}-{os.getpid()}-{time.time_ns()}",
                                  pure=False)
                futures[f] = t
            for fut in distributed.as_completed(list(futures)):
                try:
                    rec = fut.result()
                except Exception as e:  # KilledWorker, a lost connection, ...
                    rec = self._lost(futures[fut], e)
                finish(rec)
                fut.release()
        finally:
            if own:
                client.close()


class StudyTable:
    """The records of a study's members in the variants' order.

    records: one dict a member (id, variant, status, message, values,
      series, steps, simulated_time, wall_seconds, result_file, worker).
    ran: ids of the members this run() ran (the others were already done).
    wall_seconds: wall time of the run() call.
    """

    def __init__(self, study, records, ran, wall_seconds):
        self.study = study
        self.records = records
        self.ran = ran
        self.wall_seconds = wall_seconds

    def __len__(self):
        return len(self.records)

    @property
    def statuses(self):
        return [r["status"] for r in self.records]

    @property
    def failed(self):
        """Records of the members that did not end "ok"."""
        return [r for r in self.records if r["status"] != "ok"]

    def values(self, column):
        """One output column as a float array (NaN where a member has none)."""
        return np.array([r["values"].get(column, math.nan) for r in self.records], dtype=float)

    def parameter(self, path):
        """A varied key's values (NaN where a member does not change it)."""
        return np.array([r["variant"].get(path, math.nan) for r in self.records], dtype=float)

    def rows(self):
        """One flat dict a member: id, status, each varied key, each output."""
        paths = list(dict.fromkeys(p for r in self.records for p in r["variant"]))
        cols = list(self.study.outputs)
        out = []
        for r in self.records:
            row = {"id": r["id"], "status": r["status"]}
            row.update({p: r["variant"].get(p, "") for p in paths})
            row.update({c: r["values"].get(c, math.nan) for c in cols})
            row["message"] = r["message"] if r["status"] != "ok" else ""
            out.append(row)
        return out

    def to_csv(self, path):
        rows = self.rows()
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["id"])
            w.writeheader()
            w.writerows(rows)

    def __str__(self):
        rows = self.rows()
        if not rows:
            return "(no members)"
        keys = [k for k in rows[0] if k != "message"]

        def fmt(v):
            return f"{v:.6g}" if isinstance(v, float) else str(v)

        cells = [[fmt(r[k]) for k in keys] for r in rows]
        widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
        lines = ["  ".join(k.rjust(w) for k, w in zip(keys, widths))]
        for r, c in zip(rows, cells):
            line = "  ".join(v.rjust(w) for v, w in zip(c, widths))
            if r["message"]:
                line += "  " + r["message"].splitlines()[0]
            lines.append(line)
        return "\n".join(lines)
