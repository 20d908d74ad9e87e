"""Where TRE's region entries fall against the scene's sub-task events: `manipspace_regions.py`'s measures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from regions_scene import (
    CONTROL_DRAWS,
    CUBE_LIFTED_ABOVE,
    DRAWER_OPEN_BELOW,
    MAJORITY,
    MOVERS,
    OBJECTS,
    SHOWN_FROM,
    WINDOW_OPEN_ABOVE,
    WINDOWS,
    Events,
    Run,
    Scene,
    nearest_distance,
    random_steps,
)


def macro_steps(run: Run) -> np.ndarray:
    """Steps between consecutive region entries of one episode (the TE backup's span d)."""
    same = run.entry_episode[1:] == run.entry_episode[:-1]
    return (run.entry_step[1:] - run.entry_step[:-1])[same]


def entry_counts(run: Run, episodes: int) -> np.ndarray:
    return np.bincount(run.entry_episode, minlength=episodes)


def near_shares(
    run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator, select: np.ndarray | None = None
) -> dict[int, tuple[float, float, float]]:
    """For each k: (share of entries within +-k of a selected event, control mean, control sd over draws)."""
    sel = np.ones(len(events.step), bool) if select is None else select
    ref_e, ref_s = events.episode[sel], events.step[sel]
    dist = nearest_distance(run.entry_episode, run.entry_step, ref_e, ref_s, length)
    counts = entry_counts(run, episodes)
    control = [nearest_distance(*random_steps(counts, length, rng), ref_e, ref_s, length) for _ in range(CONTROL_DRAWS)]
    out = {}
    for k in WINDOWS:
        shares = np.array([np.mean(c <= k) for c in control])
        out[k] = (float(np.mean(dist <= k)), float(shares.mean()), float(shares.std()))
    return out


def event_kinds(events: Events) -> dict[str, np.ndarray]:
    """A mask over the events per kind: each mover's starts and stops, each button's toggles."""
    kinds = {}
    for i, name in enumerate(OBJECTS):
        of = events.obj == i
        if i < len(MOVERS):
            kinds[f"{name} start"], kinds[f"{name} stop"] = of & ~events.end, of & events.end
        else:
            kinds[f"{name} toggle"] = of
    return kinds


def recall_shares(
    run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator
) -> dict[str, dict[int, tuple[float, float]]]:
    """Per kind of event ("all" and event_kinds) and k: (share of those events with an entry within +-k, the same
    for random steps, mean over draws)."""
    dist = nearest_distance(events.episode, events.step, run.entry_episode, run.entry_step, length)
    counts = entry_counts(run, episodes)
    control = [
        nearest_distance(events.episode, events.step, *random_steps(counts, length, rng), length)
        for _ in range(CONTROL_DRAWS)
    ]
    kinds = {"all": np.ones(len(dist), bool), **event_kinds(events)}
    return {
        kind: {
            k: (float(np.mean(dist[of] <= k)), float(np.mean([np.mean(c[of] <= k) for c in control]))) for k in WINDOWS
        }
        for kind, of in kinds.items()
    }


def discrete_state(scene: Scene) -> np.ndarray:
    """(E, T) code of the buttons' lock states and the drawer's and window's open/closed state (16 values)."""
    t = scene.shape[1]
    drawer_open = scene.drawer[:, :t] < DRAWER_OPEN_BELOW
    window_open = scene.window[:, :t] > WINDOW_OPEN_ABOVE
    return scene.buttons[:, :t, 0] + 2 * scene.buttons[:, :t, 1] + 4 * drawer_open + 8 * window_open


def purity(labels: np.ndarray, codes: np.ndarray, n_clusters: int) -> float:
    """Share of steps whose discrete state is their cluster's most common one."""
    joint = np.bincount(labels * 16 + codes.ravel(), minlength=16 * n_clusters).reshape(n_clusters, 16)
    return float(joint.max(axis=1).sum() / len(labels))


def motion_share(run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator) -> tuple[float, float]:
    """(share of entries at a step where a cube, the drawer or the window moves, the same for the control)."""
    any_moving = events.moving.any(axis=0)
    counts = entry_counts(run, episodes)
    control = [any_moving[random_steps(counts, length, rng)].mean() for _ in range(CONTROL_DRAWS)]
    return float(any_moving[run.entry_episode, run.entry_step].mean()), float(np.mean(control))


def quartiles(x: np.ndarray) -> str:
    q1, q2, q3 = np.percentile(x, [25, 50, 75])
    return f"{q2:g} ({q1:g}-{q3:g})"


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


@dataclass(frozen=True)
class Measures:
    """What is measured on one Run."""

    macro: np.ndarray  # steps between consecutive entries of an episode
    per_episode: np.ndarray  # entries per episode
    near: dict[int, tuple[float, float, float]]  # any event
    near_end: dict[int, tuple[float, float, float]]  # a stop or a toggle
    near_start: dict[int, tuple[float, float, float]]  # a start
    recall: dict[str, dict[int, tuple[float, float]]]  # per kind of event
    purity: float  # of the discrete state (buttons, drawer, window) within clusters
    motion: tuple[float, float]
    distance: np.ndarray  # entry -> nearest event
    control_distance: np.ndarray  # random steps (one draw) -> nearest event


def measure(
    run: Run, events: Events, codes: np.ndarray, episodes: int, length: int, rng: np.random.Generator
) -> Measures:
    counts = entry_counts(run, episodes)
    return Measures(
        macro=macro_steps(run),
        per_episode=counts,
        near=near_shares(run, events, episodes, length, rng),
        near_end=near_shares(run, events, episodes, length, rng, events.end),
        near_start=near_shares(run, events, episodes, length, rng, ~events.end),
        recall=recall_shares(run, events, episodes, length, rng),
        motion=motion_share(run, events, episodes, length, rng),
        purity=purity(run.labels, codes, run.n_clusters),
        distance=nearest_distance(run.entry_episode, run.entry_step, events.episode, events.step, length),
        control_distance=nearest_distance(*random_steps(counts, length, rng), events.episode, events.step, length),
    )


def end_intervals(events: Events) -> np.ndarray:
    """Steps between consecutive end events (stops, toggles) of one episode: the data's span of a sub-task."""
    ends = events.end
    ep, st = events.episode[ends], events.step[ends]
    same = ep[1:] == ep[:-1]
    return (st[1:] - st[:-1])[same]


def coverage(events: Events, episodes: int, length: int, k: int) -> float:
    """Share of all steps within +-k of an event (the expected near-event share of uniformly random steps)."""
    grid = np.repeat(np.arange(episodes), length), np.tile(np.arange(length), episodes)
    return float(np.mean(nearest_distance(*grid, events.episode, events.step, length) <= k))


def state_label(share: float, name: str, on: str, off: str) -> str:
    """`on` where at least MAJORITY of a region's steps are in state `name`, `off` where at most 1 - MAJORITY, else
    the name and the share."""
    if share >= MAJORITY:
        return on
    return off if share <= 1 - MAJORITY else f"{name} {pct(share)}"


def entry_context(events: Events, shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """(E, T) masks of what happens at a step: each mover moves, a button toggled into this state, episode start."""
    toggled = np.zeros(shape, bool)
    sel = events.obj >= len(MOVERS)
    toggled[events.episode[sel], events.step[sel]] = True
    first = np.zeros(shape, bool)
    first[:, 0] = True
    return {**{m: events.moving[i] for i, m in enumerate(MOVERS)}, "toggle": toggled, "step 0": first}


def region_rows(run: Run, scene: Scene, events: Events, top: int) -> list[str]:
    """Markdown rows: the `top` regions by entries, with the task state of the steps in that cluster (as shares and as
    a label), and what happens at its entries."""
    e, t = scene.shape
    labels = run.labels.reshape(e, t)
    cube, buttons = scene.cube[:, :t], scene.buttons[:, :t]
    drawer_open = scene.drawer[:, :t] < DRAWER_OPEN_BELOW
    window_open = scene.window[:, :t] > WINDOW_OPEN_ABOVE
    context = entry_context(events, (e, t))
    counts = np.bincount(run.entry_region, minlength=run.n_clusters)
    lines = []
    for r in np.argsort(-counts, kind="stable")[:top]:
        at = labels == r
        entries = run.entry_region == r
        ep, st = run.entry_episode[entries], run.entry_step[entries]
        shares = {name: float(mask[ep, st].mean()) for name, mask in context.items()}
        none = float((~np.any([mask[ep, st] for mask in context.values()], axis=0)).mean())
        happens = ", ".join(f"{name} {pct(v)}" for name, v in shares.items() if v >= SHOWN_FROM)
        b0, b1 = buttons[at][:, 0].mean(), buttons[at][:, 1].mean()
        drawer, window = drawer_open[at].mean(), window_open[at].mean()
        xyz, lifted = cube[at].mean(axis=0), (cube[at][:, 2] > CUBE_LIFTED_ABOVE).mean()
        label = "; ".join(
            [
                state_label(b0, "b0 unlocked", "b0 unlocked", "b0 locked"),
                state_label(b1, "b1 unlocked", "b1 unlocked", "b1 locked"),
                state_label(drawer, "drawer open", "drawer open", "drawer closed"),
                state_label(window, "window open", "window open", "window closed"),
                state_label(
                    lifted, "cube lifted", f"cube lifted (z {xyz[2]:.2f})", f"cube down at ({xyz[0]:.2f}, {xyz[1]:.2f})"
                ),
            ]
        )
        lines.append(
            f"| {r} | {counts[r]} | {len(np.unique(ep))} | {pct(at.mean())} | {pct(b0)} | {pct(b1)} | "
            f"{pct(drawer)} | {pct(window)} | ({xyz[0]:.2f}, {xyz[1]:.2f}, {xyz[2]:.3f}) | {pct(lifted)} | "
            f"{label} | {happens + '; ' if happens else ''}none of these {pct(none)} |"
        )
    return lines


def lifted_regions(run: Run, scene: Scene) -> tuple[int, float]:
    """(regions whose steps have the cube lifted in at least half of them, their share of all entries)."""
    e, t = scene.shape
    lifted = (scene.cube[:, :t, 2] > CUBE_LIFTED_ABOVE).ravel()
    share = np.bincount(run.labels, weights=lifted, minlength=run.n_clusters) / np.maximum(
        np.bincount(run.labels, minlength=run.n_clusters), 1
    )
    air = (share >= 0.5) & run.region_mask
    return int(air.sum()), float(np.isin(run.entry_region, np.flatnonzero(air)).mean())
