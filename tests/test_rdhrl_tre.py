"""RD-HRL's transition regions (algorithms/rdhrl/tre.py): the TRE tables on a hand-built toy (next and far
entries, region classes, TE starts), its one-line errors, and prepare on real data (N chosen by App. C's rule,
the dims K-means sees)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms import rdhrl
from harness.data.dataset import GoalDataset
from harness.errors import HarnessError
from tests.rdhrl_toys import TOY_ENDS, TOY_FAR_ENTRY, TOY_FAR_VALID, TOY_LABELS, TOY_NEXT_ENTRY, TOY_TE, config


def test_tre_tables_on_the_toy() -> None:
    tables, info, _ = rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 2, waysteps=2)
    assert info["regions"] == [0, 1, 2] and info["n_regions"] == 3
    assert tables["next_entry_index"].tolist() == TOY_NEXT_ENTRY
    assert tables["far_entry_index"].tolist() == TOY_FAR_ENTRY
    assert tables["far_entry_valid"].tolist() == TOY_FAR_VALID
    assert tables["region_class"].tolist() == [0, 1, 2, -1, -1, -1]
    assert sorted(tables["te_start_index"].tolist()) == sorted(TOY_TE)
    ptr, idx = tables["region_entry_ptr"], tables["region_entry_idx"]
    assert [idx[ptr[r] : ptr[r + 1]].tolist() for r in range(3)] == [[0, 15], [3, 8], [5, 13]]


def test_tre_errors_are_one_line() -> None:
    with pytest.raises(HarnessError, match="no transition region .*more than 3 future clusters.*<= 3"):
        rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 4, waysteps=2)  # cluster 1 has the most futures: 3
    labels = np.array([0, 1, 2, 2, 0, 3, 2, 2, 1])  # Z = {2} (futures {2, 0, 1}), entered once per episode
    ends = np.zeros(9, dtype=bool)
    ends[[4, 8]] = True
    with pytest.raises(HarnessError, match="no trajectory enters two") as exc:
        rdhrl.tre_tables(labels, ends, 4, 3, waysteps=2)
    assert "\n" not in str(exc.value)


def test_prepare_on_real_data(smoke_data) -> None:
    ds, prep = smoke_data
    assert prep.info["n_clusters"] == 60 and 0 < prep.info["n_regions"] <= 60
    for key in ("labels", "next_entry_index", "has_next_entry"):
        assert prep.tables[key].shape == (ds.size,)
    assert prep.tables["region_entry_ptr"].shape == (61,)
    with pytest.raises(HarnessError, match="min_future_clusters"):  # what prepare raises on the same labels
        rdhrl.tre_tables(prep.tables["labels"], ds.episode_ends, 60, 1000, waysteps=25)


def test_prepare_chooses_n_automatically(smoke_data) -> None:
    ds, _ = smoke_data
    small = GoalDataset(
        ds.observations[:1000],
        ds.actions[:1000],
        ds.next_observations[:1000],
        np.concatenate([ds.episode_ends[:999], [True]]),
        ds.goal_dims,
    )
    prep = rdhrl.prepare(
        small, config("rdhrl", n_clusters=None, n_clusters_candidates=(4, 8, 12, 16), min_future_clusters=2)
    )
    assert prep.info["n_clusters"] == 12  # App. C rule: the only third difference belongs to N_2
    assert len(prep.info["wcss"]) == 4 and prep.info["n_clusters_candidates"] == [4, 8, 12, 16]


def test_cluster_features_choose_the_dims_k_means_sees() -> None:
    obs = np.zeros((4, 5), np.float32)
    ends = np.array([False, False, False, True])
    ant = GoalDataset(obs, np.zeros((4, 2)), obs, ends, None, meta={"maze_map": [[0]]})  # full-state goals
    point = GoalDataset(obs, np.zeros((4, 2)), obs, ends, (0, 1))  # no maze
    assert rdhrl.cluster_dims(ant, config("rdhrl")) == [0, 1, 2, 3, 4]  # "goal": all, as goals are full states
    assert rdhrl.cluster_dims(ant, config("rdhrl", cluster_features="xy")) == [0, 1]
    assert rdhrl.cluster_dims(point, config("rdhrl")) == [0, 1]
    assert rdhrl.cluster_dims(point, config("rdhrl", cluster_features="full")) == [0, 1, 2, 3, 4]
    with pytest.raises(HarnessError, match="needs a maze dataset") as exc:
        rdhrl.cluster_dims(point, config("rdhrl", cluster_features="xy"))
    assert "\n" not in str(exc.value)
    with pytest.raises(HarnessError, match="cluster_features must be 'goal', 'full', 'xy' or 'suite:NAME' .*got 'pos'"):
        config("rdhrl", cluster_features="pos")


def test_far_region_entries_skip_reentries() -> None:
    """A re-entry of the region t last entered is never the target: 0 (z0) -> 2 (z0 again) -> 4 (z2)."""
    from algorithms.common.transition_regions import extract_skeletons, far_region_entries

    labels = np.array([0, 1, 0, 1, 2, 2])
    ends = np.zeros(6, bool)
    ends[-1] = True
    skeleton = extract_skeletons(labels, np.array([True, False, True]), ends)
    assert skeleton.entry_index.tolist() == [0, 2, 4]
    index, valid = far_region_entries(skeleton, ends, 1)
    assert index.tolist() == [4, 4, 4, 4, 5, 5] and valid.tolist() == [True] * 4 + [False] * 2
