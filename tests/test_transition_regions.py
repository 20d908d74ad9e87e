"""TRE module (RD-HRL Eq. 5, 6, 12 and the Appendix C rule) on hand-computed toys."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.cluster import KMeans

from algorithms.common.transition_regions import (
    build_region_index,
    choose_n_clusters,
    cluster_states,
    extract_skeletons,
    future_diversity_index,
    plot_regions,
    third_difference_elbow,
    transition_region_mask,
    within_cluster_sum_of_squares,
)
from harness.data.maze import Maze

# Three episodes over N = 6 clusters, labels given directly. A (0 -> 2 -> 1) and B (3 -> 2 -> 4)
# cross in cluster 2; C (1 -> 0) follows. Cluster 5 is empty.
#   index:  0  1  2  3  4  5 | 6  7  8  9 10 11 | 12 13 14
TOY_LABELS = np.array([0, 0, 2, 2, 1, 1, 3, 3, 2, 2, 4, 4, 1, 1, 0])
TOY_ENDS = np.zeros(15, dtype=bool)
TOY_ENDS[[5, 11, 14]] = True
TOY_N = 6
# Within-episode successor sets: 0:{0,2}  1:{1,0}  2:{2,1,4}  3:{3,2}  4:{4}  5:{}
TOY_FUTURE_CLUSTERS = np.array([2, 2, 3, 2, 1, 0])


def test_fdi_marks_only_the_crossing_cluster() -> None:
    fdi = future_diversity_index(TOY_LABELS, TOY_ENDS, TOY_N)
    np.testing.assert_allclose(fdi, (TOY_FUTURE_CLUSTERS - 2) / TOY_N)
    np.testing.assert_allclose(fdi, [0, 0, 1 / 6, 0, -1 / 6, -2 / 6])
    assert np.flatnonzero(fdi > 0).tolist() == [2]


def test_fdi_ignores_successors_across_episode_boundaries() -> None:
    # Pairing A's last state (cluster 1, index 5) with B's first (cluster 3, index 6) would give
    # cluster 1 the futures {1, 0, 3} and make it a transition region; B's last state (4) with
    # C's first (1) would give cluster 4 the futures {4, 1}.
    one_episode = np.zeros(15, dtype=bool)
    one_episode[-1] = True
    fdi_wrong = future_diversity_index(TOY_LABELS, one_episode, TOY_N)
    np.testing.assert_allclose(fdi_wrong, [0, 1 / 6, 1 / 6, 0, 0, -2 / 6])
    fdi = future_diversity_index(TOY_LABELS, TOY_ENDS, TOY_N)
    assert fdi[1] == 0 and fdi[4] == pytest.approx(-1 / 6)


@pytest.mark.parametrize(
    ("threshold", "expected"),
    [
        (1, [True, True, True, True, True, False]),
        (2, [True, True, True, True, False, False]),
        (3, [False, False, True, False, False, False]),
    ],
)
def test_transition_region_mask_thresholds(threshold: int, expected: list[bool]) -> None:
    fdi = future_diversity_index(TOY_LABELS, TOY_ENDS, TOY_N)
    assert transition_region_mask(fdi, TOY_N, min_future_clusters=threshold).tolist() == expected


def test_default_threshold_is_fdi_positive() -> None:
    fdi = future_diversity_index(TOY_LABELS, TOY_ENDS, TOY_N)
    np.testing.assert_array_equal(transition_region_mask(fdi, TOY_N), fdi > 0)


def test_third_difference_alignment_on_hand_curve() -> None:
    # Drops of 2 up to N = 5, then 0.2: D1 = [-2,-2,-2,-.2,-.2,-.2], D2 = [0,0,1.8,0,0],
    # D3 = [0,1.8,-1.8,0]; argmax i = 1 -> candidate i + 2 = 5 (i + 1 would give 4).
    wcss = np.array([10.0, 8.0, 6.0, 4.0, 3.8, 3.6, 3.4])
    assert third_difference_elbow([2, 3, 4, 5, 6, 7, 8], wcss) == 5
    # Differences are over the candidate index, whatever the spacing.
    assert third_difference_elbow([10, 20, 30, 40, 60, 80, 100], wcss) == 40


def test_third_difference_rejects_bad_candidates() -> None:
    with pytest.raises(ValueError):
        third_difference_elbow([2, 3, 4], np.ones(3))
    with pytest.raises(ValueError):
        third_difference_elbow([2, 4, 3, 5], np.ones(4))


def six_blobs(seed: int = 0, per_blob: int = 400) -> np.ndarray:
    angles = np.arange(6) * 2 * np.pi / 6
    centres = 10.0 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    rng = np.random.default_rng(seed)
    return (centres[:, None, :] + 0.3 * rng.standard_normal((6, per_blob, 2))).reshape(-1, 2)


@pytest.mark.parametrize("minibatch", [True, False])
def test_choose_n_clusters_finds_six_blobs(minibatch: bool) -> None:
    candidates = list(range(2, 13))
    n, wcss = choose_n_clusters(six_blobs(), candidates, seed=0, minibatch=minibatch)
    assert n == 6
    assert wcss.shape == (len(candidates),)
    assert wcss[candidates.index(6)] < 0.01 * wcss[0]


def test_cluster_states_is_deterministic_and_subsamples() -> None:
    features = np.random.default_rng(1).uniform(-1, 1, size=(5000, 2))
    a = cluster_states(features, 8, seed=3, max_samples=1000)
    b = cluster_states(features, 8, seed=3, max_samples=1000)
    assert a.labels.dtype == np.int32 and a.labels.shape == (5000,) and a.centers.shape == (8, 2)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.centers, b.centers)
    assert a.wcss == b.wcss
    # Labels are nearest centroids of all rows and WCSS (Eq. 12) is summed over all rows.
    nearest = np.argmin(((features[:, None, :] - a.centers[None]) ** 2).sum(-1), axis=1)
    np.testing.assert_array_equal(a.labels, nearest)
    assert a.wcss == pytest.approx(((features - a.centers[a.labels]) ** 2).sum())


def test_wcss_matches_sklearn_inertia() -> None:
    features = six_blobs(seed=2)
    clustering = cluster_states(features, 6, seed=0, minibatch=False, max_samples=None)
    inertia = KMeans(6, n_init=3, random_state=0).fit(features).inertia_
    assert clustering.wcss == pytest.approx(inertia, rel=1e-6)
    assert within_cluster_sum_of_squares(features, clustering.labels, clustering.centers) == clustering.wcss


# Skeleton toy over N = 5 clusters, regions Z = {1, 2}.
#   index:   0  1  2  3  4  5  6  7 |  8  9 10 11 12
SKEL_LABELS = np.array([0, 1, 1, 2, 0, 1, 3, 1, 1, 1, 4, 2, 2])
SKEL_ENDS = np.zeros(13, dtype=bool)
SKEL_ENDS[[7, 12]] = True
SKEL_MASK = np.array([False, True, True, False, False])


def test_skeleton_per_transition_arrays() -> None:
    skeleton = extract_skeletons(SKEL_LABELS, SKEL_MASK, SKEL_ENDS)
    assert skeleton.in_region.tolist() == [0, 1, 1, 1, 0, 1, 0, 1, 1, 1, 0, 1, 1]
    # 3 enters region 2 straight from region 1; 8 is an entry only because episode 1 starts there
    # (its predecessor 7 has the same label, but belongs to episode 0).
    assert np.flatnonzero(skeleton.entry).tolist() == [1, 3, 5, 7, 8, 11]
    assert skeleton.next_entry_index.tolist() == [1, 3, 3, 5, 5, 7, 7, 7, 11, 11, 11, 12, 12]
    assert skeleton.has_next_entry.tolist() == [1, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 0, 0]
    assert skeleton.next_entry_index.dtype == np.int32


def test_episode_skeletons() -> None:
    skeleton = extract_skeletons(SKEL_LABELS, SKEL_MASK, SKEL_ENDS)
    assert skeleton.num_episodes == 2
    regions, times = skeleton.episode_skeleton(0)
    assert regions.tolist() == [1, 2, 1, 1] and times.tolist() == [1, 3, 5, 7]
    regions, times = skeleton.episode_skeleton(1)
    assert regions.tolist() == [1, 2] and times.tolist() == [0, 3]


def test_episode_without_regions_has_empty_skeleton() -> None:
    skeleton = extract_skeletons(TOY_LABELS, np.array([False, False, True, False, False, False]), TOY_ENDS)
    regions, times = skeleton.episode_skeleton(2)
    assert regions.size == 0 and times.size == 0
    assert skeleton.next_entry_index[12:].tolist() == [14, 14, 14]
    assert not skeleton.has_next_entry[12:].any()


def test_region_index_csr() -> None:
    skeleton = extract_skeletons(SKEL_LABELS, SKEL_MASK, SKEL_ENDS)
    index = build_region_index(SKEL_LABELS, skeleton, 5)
    assert index.region_entry_ptr.tolist() == [0, 0, 4, 6, 6, 6]
    assert index.region_entry_idx.tolist() == [1, 5, 7, 8, 3, 11]
    assert index.entries(1).tolist() == [1, 5, 7, 8] and index.entries(2).tolist() == [3, 11]


def test_te_sampler_draws_uniform_entries_through_the_csr_index() -> None:
    """RD-HRL's real TE sampler (`te_batch`, cross-trajectory s_{t2}) on the skeleton toy's index: s_{t2} is an
    entry of the region t2' enters, each of that region's entries about equally often (the first and last too)."""
    import jax

    from algorithms import rdhrl
    from harness.data.dataset import GoalDataset
    from harness.data.samplers import device_tables
    from harness.registry import get_algorithm

    skeleton = extract_skeletons(SKEL_LABELS, SKEL_MASK, SKEL_ENDS)
    index = build_region_index(SKEL_LABELS, skeleton, 5)
    obs = np.stack([np.arange(13, dtype=np.float32), np.zeros(13, np.float32)], axis=1)
    tables = device_tables(
        GoalDataset(obs, np.zeros((13, 2), np.float32), obs + 0.5, SKEL_ENDS),
        {
            "labels": SKEL_LABELS.astype(np.int32),
            "next_entry_index": skeleton.next_entry_index,
            "te_start_index": skeleton.entry_index[skeleton.has_next_entry[skeleton.entry_index]].astype(np.int32),
            "region_entry_ptr": index.region_entry_ptr,
            "region_entry_idx": index.region_entry_idx,
        },
    )
    cfg = get_algorithm("rdhrl").config("smoke", {"batch_size": 8192})
    batch = jax.jit(rdhrl.te_batch, static_argnums=2)(jax.random.PRNGKey(0), tables, cfg)
    t2_own, t2 = np.asarray(batch["te_next_entry"]), np.asarray(batch["te_target_index"])
    for region, entries in ((1, [1, 5, 7, 8]), (2, [3, 11])):
        drawn = t2[SKEL_LABELS[t2_own] == region]
        assert len(drawn) > 1000 and set(drawn.tolist()) <= set(entries), (region, sorted(set(drawn.tolist())))
        share = np.array([(drawn == e).mean() for e in entries])
        np.testing.assert_allclose(share, 1 / len(entries), atol=0.05, err_msg=f"region {region}: {share}")


def test_plot_regions_writes_png_and_pdf(tmp_path) -> None:
    maze = Maze(np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]]), 4.0, 4.0)
    xy = np.random.default_rng(0).uniform(-2, 2, size=(len(SKEL_LABELS), 2))
    written = plot_regions(xy, SKEL_LABELS, SKEL_MASK, maze, tmp_path / "regions.pdf")
    assert written == [tmp_path / "regions.png", tmp_path / "regions.pdf"]
    assert all(p.stat().st_size > 0 for p in written)
