"""RD-HRL's configuration: `RDHRLConfig` (HIQL's fields plus TRE / TE / TI and the ablation switches), its
RD-HRL-specific checks, and the cpu / smoke profiles.

The switches are `Literal` fields, checked by the engine's one validator (harness.plugin.choice_problem)
in every profile and after every override; `validate` holds only what that cannot say: the "suite:NAME"
form of cluster_features and the checks that read two fields.

Eq. 10's beta (`ti_alpha`): the paper gives no value (Eq. 3's beta is HIQL's AWR temperature; Eq. 10 raises a
beta to the power d). The default is 10.0 under `ti_weighting="per-step"` (exp(10 A^TI / d): the advantage per
step of the macro-step, chosen in reports/rdhrl-diagnosis.md); `rdhrl-paper` uses Eq. 10's beta-d form with
beta = 1.0 (beta^d = 1 at every d, so AWR at temperature 1), because HIQL's 3 raised to d and capped at
TI_TEMPERATURE_CAP makes exp(beta^d A^TI) close to a sign filter; None reads the task's high_alpha.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

from algorithms import hiql
from harness.errors import HarnessError

CLUSTER_FEATURES = ("goal", "full", "xy")  # or "suite:NAME" (SUITE_FEATURES)
SUITE_FEATURES = "suite:"  # cluster_features "suite:NAME": the dataset's meta["feature_sets"][NAME]


@dataclass(frozen=True)
class RDHRLConfig(hiql.HierarchicalConfig):
    """RD-HRL's settings: HIQL's (hiql.HierarchicalConfig), then TRE's, TE's, TI's, the ablation switches and
    acting's; the comments name each field's symbol and equation in the paper, or say that the paper is silent.

    Where the code's defaults and the suites' differ (reports/configs.md lists every cell's resolved config): the
    fields RD-HRL shares with HIQL take the "hierarchical" rows (hiql.HierarchicalConfig says which), and the suites'
    "rdhrl" rows (suites/*.py, suites/locomaze.py's mazes) set TRE per task:
      * cluster_features: the code's "goal" runs on pointmaze (its goal dims are x-y), the D4RL antmaze tasks (and
        their -gen twins: all 29 dims), kitchen, CALVIN and ogbench; "xy" on antmaze-*-{navigate,stitch}; "suite:task"
        on manipspace.
      * n_clusters: the code's 60 (App. G.4's best N) everywhere but the generated mazes (pointmaze-*,
        antmaze-*-{navigate,stitch}): 20, 35, 66, 68 on medium, large, giant, ultra.
      * min_future_clusters: the code's 3 (the paper's FDI > 0) everywhere but those mazes: 4.
    `rdhrl-paper` takes the "hierarchical" rows but not the "rdhrl" ones: it runs its own TRE settings everywhere.
    """

    # TRE (Eq. 5-6, App. C)
    n_clusters: int | None = 60  # N; None = automatic (App. C, third difference of WCSS)
    n_clusters_candidates: tuple[int, ...] = (10, 20, 30, 40, 50, 60, 70, 80, 90, 100)  # App. C's {N_1, ..., N_n}
    min_future_clusters: int = 3  # Z = {c : FDI(c) * N + 2 >= this}; 3 is the paper's FDI > 0
    # CLUSTER_FEATURES: "goal": the suite's goal dims; "full": all dims; "xy": a maze agent's position;
    # or "suite:NAME": a suite's set (a str, not a Literal, for that form)
    cluster_features: str = "goal"
    tre_seed: int = 0  # K-Means' seed (Eq. 5; its initial centroids and subsample), the same for every training seed
    # TE (Eq. 8-9) and TI (Eq. 10)
    te_hidden_dims: tuple[int, ...] = (512, 512, 512)  # TE's MLP (Table 4's second "TI module dimensions" row: TE's)
    ti_hidden_dims: tuple[int, ...] = (256, 256)  # TI's MLP (Table 4's "TI module dimensions")
    ti_alpha: float | None = 10.0  # beta of Eq. 10 ("beta-d": exp(beta^d A^TI)); None = high_alpha
    # "beta-d" (Eq. 10 literally) | "per-step" (A^TI normalised by d: exp(ti_alpha * A^TI / d))
    ti_weighting: Literal["beta-d", "per-step"] = "per-step"
    # "absolute" (Gaussian over s_z) | "residual" (s + Delta) | "categorical" (a softmax over Z + {g})
    ti_head: Literal["absolute", "residual", "categorical"] = "residual"
    # categorical: a region's g^TI = its entry nearest the agent | its "medoid"
    ti_entry: Literal["nearest", "medoid"] = "nearest"
    ti_goal_clip: bool = True  # g itself is the TI target when the own trajectory reaches g before s_z
    te_expectile: float = 0.7  # IQL expectile tau of TE's loss (Eq. 8 writes a plain regression; HIQL's V uses 0.7)
    # TE's start states s_{t1}: "entries" (region entry steps) | "every-state" (any step; its macro-step ends at
    # its trajectory's next entry), so TE is trained wherever A^TI, -TRE and -TI read it (algorithms.rdhrl.te)
    te_starts: Literal["entries", "every-state"] = "entries"
    # A^TI's baseline at s_t: "te" (Eq. 10: TE(s_z, g) - TE(s_t, g)) | "value" (TE(s_z, g) - V(s_t, g), V trained at
    # every state); on HIQL's scale only (te_reward="negative")
    ti_baseline: Literal["te", "value"] = "te"
    # the categorical head's class g: "one" (weight 1) | "eq10" (Eq. 10's weight, like every class, with
    # TE(g, g) := the value of being at g: 0 on HIQL's scale, 1 under Eq. 9's reward)
    ti_goal_class_weight: Literal["one", "eq10"] = "one"
    # "negative": HIQL's -1 per step over the macro-step; "paper": Eq. 9's {0, 1}
    te_reward: Literal["negative", "paper"] = "negative"
    # ablations (Section 4.3, App. G.3)
    cross_trajectory: bool = True  # False = RD-HRL-CU
    ti_target: Literal["next-entry", "region-h", "2H"] = "region-h"  # Eq. 10 literally | default | RD-HRL-TRE
    use_high_policy: bool = True  # False = RD-HRL-HP
    ti_advantage: Literal["te", "value"] = "te"  # "value" = RD-HRL-TE
    use_ti: bool = True  # False = RD-HRL-TI
    # acting (the paper is silent; see algorithms.rdhrl.acting)
    ti_hold_steps: int | None = None  # keep g^TI up to this many steps; None = H; 0 = re-plan every step
    ti_reached_steps: float = 5.0  # with ti_hold_steps > 0: re-plan once V says g^TI is this near
    # with ti_hold_steps > 0: g^TI also counts as reached within this distance in the reach features (the agent's
    # x-y on the mazes, else the goal dims); categorical: its region then counts as entered; 0 = no such test
    ti_reached_distance: float = 0.0
    direct_goal_steps: int | None = 0  # g replaces g^TI when V says g is this near; None = 2H; 0 = never
    # "nearest-entry": a Gaussian head's g^TI moved onto the data's nearest region entry state (std units over the
    # entries) when it is planned; "none": acted on as the head gives it
    ti_project: Literal["none", "nearest-entry"] = "none"

    def __post_init__(self) -> None:  # a bad combination fails where the config is made (e.g. --set), in one line
        validate(self)


# The fields above that only acting reads (algorithms.rdhrl.acting, the TI heads' reached tests): a change of
# one trains the same parameters, so `harness reevaluate` may apply it to trained checkpoints.
ACTING_READS = ("ti_hold_steps", "ti_reached_steps", "ti_reached_distance", "direct_goal_steps", "ti_project")


def validate(cfg: RDHRLConfig) -> None:
    """RD-HRL's own checks (the Literal fields are the engine's): cluster_features' "suite:NAME" form, and
    the combinations of fields that cannot work."""
    named_set = cfg.cluster_features.startswith(SUITE_FEATURES) and len(cfg.cluster_features) > len(SUITE_FEATURES)
    if cfg.cluster_features not in CLUSTER_FEATURES and not named_set:
        raise HarnessError(
            f"cluster_features must be {', '.join(map(repr, CLUSTER_FEATURES))} or '{SUITE_FEATURES}NAME' (a feature "
            f"set the suite declares); got {cfg.cluster_features!r}"
        )
    if cfg.ti_head == "categorical" and cfg.ti_target == "2H":
        raise HarnessError("ti_head='categorical' chooses among regions; ti_target='2H' is not one (use 'residual')")
    if cfg.ti_goal_class_weight != "one" and cfg.ti_head != "categorical":
        raise HarnessError("ti_goal_class_weight weighs the categorical head's class g; it needs ti_head='categorical'")
    if cfg.ti_baseline == "value" and (not cfg.train_value or cfg.te_reward != "negative"):
        raise HarnessError("ti_baseline='value' needs train_value=True and te_reward='negative' (V's scale is HIQL's)")
    if cfg.ti_project != "none" and cfg.ti_head == "categorical":
        raise HarnessError("ti_project moves a Gaussian head's g^TI; the categorical head's already is an entry state")
    if cfg.ti_advantage == "value" and not cfg.train_value:
        raise HarnessError("ti_advantage='value' needs train_value=True (there is no V to use)")


def profiles(paper: RDHRLConfig) -> dict[str, RDHRLConfig]:
    """hiql.profiles (cpu: 2x256 nets, batch 128; smoke: tiny), with the TE/TI nets reduced alike."""
    base = hiql.profiles(paper)
    return {
        "paper": base["paper"],
        "cpu": dataclasses.replace(base["cpu"], te_hidden_dims=(256, 256)),
        "smoke": dataclasses.replace(base["smoke"], te_hidden_dims=(32, 32), ti_hidden_dims=(32, 32)),
    }
