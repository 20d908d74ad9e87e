"""The RD-HRL family's Algorithm values (Section 4.3, App. G.3, G.7): RD-HRL, its literal reading and the
ablations, every variant a config of one code path (registered by the `harness.algorithms` entry points)."""

from __future__ import annotations

from algorithms.rdhrl.acting import act, act_init, act_step
from algorithms.rdhrl.config import ACTING_READS, RDHRLConfig, profiles
from algorithms.rdhrl.training import init, sample, update
from algorithms.rdhrl.tre import PREPARE_READS, prepare, report_prepared
from harness.plugin import Algorithm


def _algorithm(
    name: str,
    display_name: str,
    description: str,
    paper: RDHRLConfig,
    families: tuple[str, ...] = ("hierarchical", "hierarchical-awr", "rdhrl"),
) -> Algorithm:
    return Algorithm(
        name=name,
        display_name=display_name,
        description=description,
        configs=profiles(paper),
        init=init,
        update=update,
        act=act,
        sample=sample,
        prepare=prepare,
        act_init=act_init,
        act_step=act_step,
        report_prepared=report_prepared,
        prepare_reads=PREPARE_READS,
        acting_reads=ACTING_READS,
        families=families,
    )


RDHRL = _algorithm(
    "rdhrl",
    "RD-HRL",
    "RD-HRL: HIQL + TRE transition regions, TE region value, TI decision-level targets",
    RDHRLConfig(),
)


# The paper read literally, on every suite: it takes HIQL's settings rows (Table 4: "other hyperparameters consistent
# with HIQL") but none of the family's TRE rows (x-y features on the ant, >= 4 successors for Z, N per maze).
RDHRL_PAPER = _algorithm(
    "rdhrl-paper",
    "RD-HRL (literal)",
    "RD-HRL read literally: K-Means on the goal dims with N by App. C, Z = {FDI > 0}, TI = Gaussian over the "
    "next region entry (episode end if none), weight exp(beta^d A) with its own beta, Eq. 9's {0,1} TE reward, "
    "re-planned every step",
    RDHRLConfig(
        cluster_features="goal",  # Eq. 5 over {s ~ D} in the goal dims (Table 4: 29 on antmaze)
        n_clusters=None,  # App. C: the third difference of the WCSS curve
        min_future_clusters=3,  # Z = {c : FDI(c) > 0}
        ti_target="next-entry",
        ti_goal_clip=False,
        ti_head="absolute",
        ti_weighting="beta-d",
        # Eq. 10's beta: the paper gives no value. 1.0 makes beta^d = 1 at every d, i.e. AWR at temperature 1 on
        # A^TI; a beta > 1 (HIQL's 3) with the 1e4 cap on beta^d is close to a sign filter on A^TI.
        ti_alpha=1.0,
        te_reward="paper",
        ti_hold_steps=0,
    ),
    families=("hierarchical", "hierarchical-awr"),  # not "rdhrl": the family's suite rows do not reach it
)


RDHRL_TRE = _algorithm(
    "rdhrl-tre",
    "RD-HRL-TRE",
    "RD-HRL-TRE: TI learns s_{t+2H} instead of transition regions",
    RDHRLConfig(ti_target="2H"),
)  # s_{t+2H} is no region: it needs a state head, as the default's (one field from it, tested)


RDHRL_HP = _algorithm(
    "rdhrl-hp",
    "RD-HRL-HP",
    "RD-HRL-HP: no high-level policy; pi^l receives phi(s, g^TI)",
    RDHRLConfig(use_high_policy=False),
)


RDHRL_TE = _algorithm(
    "rdhrl-te", "RD-HRL-TE", "RD-HRL-TE: TI advantage from V instead of TE", RDHRLConfig(ti_advantage="value")
)


RDHRL_CU = _algorithm(
    "rdhrl-cu", "RD-HRL-CU", "RD-HRL-CU: TE without cross-trajectory updates", RDHRLConfig(cross_trajectory=False)
)


RDHRL_TI = _algorithm(
    "rdhrl-ti", "RD-HRL-TI", "RD-HRL-TI: no TI; HIQL's pi^h trained with the TE advantage", RDHRLConfig(use_ti=False)
)


RDHGCBC = _algorithm(
    "rdhgcbc",
    "RD-HGCBC",
    "RD-HGCBC: HGCBC + the reliability-driven decision mechanism (TI/TE)",
    RDHRLConfig(low_alpha=0.0, high_alpha=0.0, rep_dim=None, train_value=False, high_p_randomgoal=0.0),
    families=("hierarchical", "rdhrl"),  # HGCBC's base: no value, AWR temperatures 0
)
