"""A campaign's rows: its labels, campaign.csv's columns, and reading them back to resume an
interrupted campaign (only for the same manifest: the scenario and the seed)."""
import csv
import io
import json
import math
from pathlib import Path
from typing import Dict, List

from caves_common.validation import ConfigError, brief

# a campaign's labels -> (controller, recovery on): VET as shipped, the paper's VET, the baseline
LABELS = {"vet": ("vet", True), "vet_paper": ("vet", False), "baseline": ("baseline", False)}


FORCE_RANGE_N = (5.0, 25.0)   # the pushes of a campaign's variants, N
FIELDS = ("trial", "controller", "force_n", "direction_rad", "time_s", "dropout_s", "seed",
          "formation_broken", "max_projected_distance_m", "recovery_time_s", "status")


MANIFEST = "campaign.json"   # what a campaign directory holds: resumed only for the same one


def _typed(row: Dict, where: str) -> Dict:
    """A campaign.csv row read back with the types the runs gave it; a value that is not what a
    run writes is a ConfigError naming the row and the column."""
    def value(key: str, kind, optional: bool = False):
        text = row[key]
        if optional and text == "":
            return None
        try:
            number = kind(text)
        except (TypeError, ValueError):
            number = None
        if number is None or (kind is float and not math.isfinite(number)):
            raise ConfigError("%s, column %s: %s is not a%s %s" % (
                where, key, brief(text), "n" if kind is int else "",
                "integer" if kind is int else "finite number"))
        return number

    out = dict(row)
    if row["controller"] not in LABELS:
        raise ConfigError("%s, column controller: %s is not one of %s"
                          % (where, brief(row["controller"]), ", ".join(LABELS)))
    for key in ("trial", "seed"):
        out[key] = value(key, int)
    for key in ("force_n", "direction_rad", "time_s", "dropout_s"):
        out[key] = value(key, float)
    if row["formation_broken"] not in ("True", "False"):
        raise ConfigError("%s, column formation_broken: %s is not True or False"
                          % (where, brief(row["formation_broken"])))
    out["formation_broken"] = row["formation_broken"] == "True"
    out["max_projected_distance_m"] = value("max_projected_distance_m", float)
    out["recovery_time_s"] = value("recovery_time_s", float, optional=True)
    return out


def resume(out: Path, manifest: Dict, trees: List[Dict]) -> List[Dict]:
    """The finished runs of the same campaign already in ``out`` (none for a new directory); a
    directory holding another campaign is refused rather than mixed, and so is a campaign.csv
    that is not what the runs wrote (columns, values, controllers, a trial's seed, a run twice):
    nothing is resumed from it, nor is it rewritten."""
    path, csv_path = out / MANIFEST, out / "campaign.csv"
    if path.exists():
        try:
            held = json.loads(path.read_text())
        except (ValueError, UnicodeDecodeError) as error:
            raise ConfigError("%s is not a campaign's manifest (%s): choose another --out, or "
                              "remove it to start afresh" % (path, error)) from None
        if held != manifest:
            raise ConfigError("%s holds another campaign (scenario or seed differ): choose "
                              "another --out" % out)
        if csv_path.exists():
            return _finished_rows(csv_path, trees)
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return []


def _finished_rows(csv_path: Path, trees: List[Dict]) -> List[Dict]:
    """The rows of runs that finished (status ok) of the trials still asked for."""
    fix = "; remove %s to run the campaign afresh" % csv_path
    try:
        return _read_rows(csv_path, trees, fix)
    except (csv.Error, UnicodeDecodeError) as error:
        raise ConfigError("%s is not a campaign's CSV: %s%s" % (csv_path, error, fix)) from None


def _read_rows(csv_path: Path, trees: List[Dict], fix: str) -> List[Dict]:
    with open(csv_path, newline="", encoding="utf-8") as stream:
        reader = csv.DictReader(stream)
        if tuple(reader.fieldnames or ()) != FIELDS:
            raise ConfigError("%s: columns %s, expected %s%s" % (
                csv_path, brief(reader.fieldnames), ", ".join(FIELDS), fix))
        rows, seen = [], set()
        for n, raw in enumerate(reader, start=2):
            where = "%s line %d" % (csv_path, n)
            if None in raw or None in raw.values():
                raise ConfigError("%s: expected %d columns%s" % (where, len(FIELDS), fix))
            if raw["status"] != "ok":
                continue
            try:
                row = _typed(raw, where)
            except ConfigError as error:
                raise ConfigError("%s%s" % (error, fix)) from None
            if not 0 <= row["trial"]:
                raise ConfigError("%s, column trial: %d is negative%s" % (where, row["trial"], fix))
            if row["trial"] >= len(trees):
                continue                         # resumed with fewer trials: kept aside
            if row["seed"] != trees[row["trial"]]["seed"]:
                raise ConfigError("%s: trial %d has seed %d, this campaign's is %d%s" % (
                    where, row["trial"], row["seed"], trees[row["trial"]]["seed"], fix))
            key = (row["trial"], row["controller"])
            if key in seen:
                raise ConfigError("%s: trial %d %s is there twice%s" % (where, key[0], key[1],
                                                                         fix))
            seen.add(key)
            rows.append(row)
    return rows


def csv_text(rows: List[Dict]) -> str:
    """campaign.csv's text: the header and the rows."""
    stream = io.StringIO(newline="")
    writer = csv.DictWriter(stream, fieldnames=FIELDS)
    writer.writeheader()
    writer.writerows(rows)
    return stream.getvalue()
