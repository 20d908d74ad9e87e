"""Column keys of a report table: an algorithm, or "algo[overrides]"; their shown names and order."""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Iterator, Mapping, Sequence

import pandas as pd

from harness.errors import HarnessError
from harness.registry import algorithms

MODES = {  # a run's score, by --mode: what the table's caption says it is
    "final": "final evaluation of each run",
    "best": "best evaluation of each run over training",
    "mean": "mean over each run's evaluations (its learning curve's normalised area)",
}
FORMATS = ("markdown", "latex", "csv")
AXES = ("task", "algo")
STATS = ("mean", "std", "n", "n_expected", "n_failed", "n_unfinished")
CELL = ["task", "algo", "overrides", "seed"]
PUBLISHED = " (published)"


class _DisplayNames(Mapping[str, str]):
    """Each registered algorithm's `display_name` by its name, read from the registry when first used."""

    def __getitem__(self, name: str) -> str:
        return algorithms()[name].display_name

    def __iter__(self) -> Iterator[str]:
        return iter(algorithms())

    def __len__(self) -> int:
        return len(algorithms())


DISPLAY_NAMES: Mapping[str, str] = _DisplayNames()


def check_choice(value: str, valid: Collection[str], what: str) -> None:
    """Raise a one-line HarnessError unless `value` is one of `valid` (`what` names the option)."""
    if value not in valid:
        raise HarnessError(f"unknown {what} {value!r}; valid choices: {', '.join(valid)}")


def column_key(algo: str, overrides: str) -> str:
    """A table column: the algorithm, or "algo[overrides]" when the cell has config overrides."""
    return f"{algo}[{overrides}]" if overrides else algo


def split_key(key: str) -> tuple[str, str]:
    """A column key's (algorithm, overrides): "algo[n=60]" -> ("algo", "n=60"), "algo" -> ("algo", "")."""
    algo, _, rest = key.partition("[")
    return algo, rest[:-1]


def display_label(key: str, names: Mapping[str, str] = DISPLAY_NAMES) -> str:
    """The shown name of a column key: "algo[n=60]" -> "Algo[n=60]", "algo (published)" -> "Algo (published)"
    for names = {"algo": "Algo"}; algorithms missing from `names` keep their name."""
    base = key.removesuffix(PUBLISHED)
    algo, overrides = split_key(base)
    return column_key(names.get(algo, algo), overrides) + key[len(base) :]


def parse_overrides(overrides: str) -> dict[str, str]:
    """An overrides string as a dict: n_clusters=60,waysteps=25 -> {"n_clusters": "60", "waysteps": "25"}."""
    items = re.split(r",(?=[^,=]+=)", overrides) if overrides else []
    return dict(item.split("=", 1) for item in items)


def as_number(text: str) -> float | None:
    """An override's value as a float, or None where it is not a number."""
    try:
        return float(text)
    except ValueError:
        return None


def _overrides_order(overrides: str) -> tuple[tuple[int, float, str], ...]:
    """Sort key: no overrides first, then by each value, numerically where it is a number."""
    values = parse_overrides(overrides).values()
    return tuple((0, num, "") if (num := as_number(v)) is not None else (1, 0.0, v) for v in values)


def with_keys(frame: pd.DataFrame) -> pd.DataFrame:
    """`frame` (with algo and overrides columns) plus a `key` column: each row's column key."""
    return frame.assign(key=[column_key(a, o) for a, o in zip(frame["algo"], frame["overrides"])])


def ordered_keys(frame: pd.DataFrame, algos: Sequence[str] | None) -> list[str]:
    """The column keys of `frame` in table order: by `algos` (algorithms not in it after, by name), then each
    algorithm's overrides numerically (so n=100 comes after n=20)."""
    rank = {a: i for i, a in enumerate(algos or ())}
    pairs = frame[["algo", "overrides"]].drop_duplicates().itertuples(index=False)
    ordered = sorted(pairs, key=lambda p: (rank.get(p.algo, len(rank)), p.algo, _overrides_order(p.overrides)))
    return [column_key(p.algo, p.overrides) for p in ordered]


def measured_keys(keys: Iterable[str]) -> list[str]:
    """`keys` without the published columns ("X (published)")."""
    return [k for k in keys if not k.endswith(PUBLISHED)]
