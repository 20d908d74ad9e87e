"""RD-HRL (Reliability-Driven HRL, "Generating Reliable Sub-Goals for Long-Horizon Sparse-Reward
Tasks") and its ablations, one code path built on `algorithms.hiql`; every variant is a config.

The reliability-driven decision mechanism is added to HIQL, one module a part of the paper:
  tre       TRE (offline, `prepare`, Eq. 5-6): K-Means blocks of the states, transition regions Z by FDI,
            the skeleton tau_hat of every trajectory, the CSR index of region entry states, the TI
            targets of every step and one representative entry state per region.
  te        TE (Eq. 8-9): a twin goal value TE(s, g) updated only between consecutive region entries
            s_{t1} in z_i -> s_{t2} in z_{i+1}, where s_{t2} is any trajectory's entry state of z_{i+1}
            (cross-trajectory backup), discount gamma^d and the reward of reaching g on [t1, t2'] (Eq. 9).
  ti        TI (Eq. 10): TI(g^TI | s, g), AWR-trained on the own trajectory's region entry s_z with a weight
            from A^TI = TE(s_z, g) - TE(s_t, g); one object per head kind (absolute, residual, categorical).
  training  Algorithm 1: pi^h (Eq. 3 with g := s_z), pi^l (Eq. 4) and V (Eq. 11) are HIQL's
            (hiql.advantages / actor_losses / value_loss), updated with TI and TE.
  acting    Eq. 7, Algorithm 2: g^TI = TI(s, g), g^h = pi^h(s, g^TI), a = pi^l(s, g^h), g^TI held.
  config    RDHRLConfig (the switches are Literal fields) and its profiles.
  variants  the Algorithm values below.
Each module's docstring gives the choices made where the paper is silent.

Variants (Section 4.3, App. G.3, G.7), all `RDHRLConfig` fields:
  rdhrl-paper  Eq. 10 / Eq. 9 read literally (see the decision-level target in `ti`)
  rdhrl-tre  ti_target="2H"          TI learns s_{min(t+2H, end)} instead of a region entry
  rdhrl-hp   use_high_policy=False   no pi^h at acting time: pi^l receives phi(s, g^TI)
  rdhrl-te   ti_advantage="value"    A^TI = V(s_z, g) - V(s_t, g) instead of TE (TE still trained, unused)
  rdhrl-cu   cross_trajectory=False  TE bootstraps from the own trajectory's entry s_{t2'} only
  rdhrl-ti   use_ti=False            no TI; pi^h trained on HIQL's goals with A^h from TE; acts as HIQL
  rdhgcbc    HGCBC's config (no V, BC temperatures 0, pi^h over raw states) + TI/TE

This package re-exports the Algorithm values (the entry points name them here), RDHRLConfig (checkpoints
made before the split pickle it as algorithms.rdhrl.RDHRLConfig) and the functions that code outside it
(tests, reports) calls.
"""

from algorithms.rdhrl.acting import act, act_init, act_step, decision_target
from algorithms.rdhrl.config import RDHRLConfig
from algorithms.rdhrl.te import data_error_batch, data_errors, steps_from_te, steps_from_value, te_batch, te_values
from algorithms.rdhrl.ti import (
    TI_TEMPERATURE_CAP,
    entries_by_class,
    medoid_entry,
    nearest_entry,
    onto_entries,
    region_of,
    ti_batch,
    ti_choice,
    ti_head_output,
    ti_loss,
    ti_network,
    ti_prediction,
    ti_weights,
)
from algorithms.rdhrl.training import init, rdhrl_loss, sample
from algorithms.rdhrl.tre import cluster_dims, prepare, tre_tables
from algorithms.rdhrl.variants import (
    RDHGCBC,
    RDHRL,
    RDHRL_CU,
    RDHRL_HP,
    RDHRL_PAPER,
    RDHRL_TE,
    RDHRL_TI,
    RDHRL_TRE,
)

__all__ = [
    "RDHGCBC",
    "RDHRL",
    "RDHRL_CU",
    "RDHRL_HP",
    "RDHRL_PAPER",
    "RDHRL_TE",
    "RDHRL_TI",
    "RDHRL_TRE",
    "TI_TEMPERATURE_CAP",
    "RDHRLConfig",
    "act",
    "act_init",
    "act_step",
    "cluster_dims",
    "data_error_batch",
    "data_errors",
    "decision_target",
    "entries_by_class",
    "init",
    "medoid_entry",
    "nearest_entry",
    "onto_entries",
    "prepare",
    "rdhrl_loss",
    "region_of",
    "sample",
    "steps_from_te",
    "steps_from_value",
    "te_batch",
    "te_values",
    "ti_batch",
    "ti_choice",
    "ti_head_output",
    "ti_loss",
    "ti_network",
    "ti_prediction",
    "ti_weights",
    "tre_tables",
]
