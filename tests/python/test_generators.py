"""Generators from Python equal the committed C++ goldens (tests/data/synthetic/, random/) and a
numpy reference of the Markov chain written here (docs/reference.md section 1.1)."""
import math

import numpy as np
import pytest

import synthrl
from conftest import fnv1a, read_blocks, read_random_golden


def check_ids(ids, block):
    assert int(ids.astype(np.int64).sum()) == int(block["values"]["sum"])
    for r, row in enumerate(block["rows"]):
        assert ids[r].tolist() == row, f"row {r}"
    assert fnv1a(ids) == int(block["values"]["fnv"])


def mc_config(v):
    return synthrl.MarkovChainConfig(states=int(v["states"]), order=int(v["order"]),
                                     temperature=float(v["temperature"]),
                                     streams=int(v["streams"]), batch=int(v["batch"]),
                                     length=int(v["length"]), seed=int(v["seed"]))


def iterations(gen, v):
    first, count = int(v["first_iteration"]), int(v["iterations"])
    return np.concatenate([gen.generate_iteration(first + k) for k in range(count)])


def test_markov_chain_equals_the_goldens():
    cases = 0
    for b in read_blocks("mc.txt"):
        if b["kind"] != "mc":
            continue
        chain = synthrl.MarkovChain(mc_config(b["values"]), threads=1 + cases % 2)
        ids = iterations(chain, b["values"])
        check_ids(ids, b)
        if "csv_md5" in b["values"]:
            import hashlib
            csv = "".join(",".join(map(str, r)) + "\n" for r in ids.tolist())
            assert hashlib.md5(csv.encode()).hexdigest() == b["values"]["csv_md5"]
        cases += 1
    assert cases >= 55


def test_markov_chain_rows_equal_the_goldens():
    blocks = [b for b in read_blocks("mc.txt") if b["kind"] == "mc_rows"]
    assert blocks
    for b in blocks:
        chain = synthrl.MarkovChain(states=int(b["values"]["states"]))
        for key, rest in b["lines"]:
            if key != "prob":
                continue
            v = [float(x) for x in rest.split()]
            np.testing.assert_allclose(chain.transition_row([int(v[0])]), v[1:], rtol=1e-14)
        p0 = [float(x) for x in b["values"]["prob0"].split()]
        np.testing.assert_allclose(chain.initial_distribution, p0, rtol=1e-14)


def numpy_row(ctx, V, tau, S0):
    """The reference row rule: softmax(default_rng([c + 1 + S0 ...]).random(V) / tau)."""
    u = np.random.default_rng([int(c) + 1 + S0 for c in ctx]).random(V)
    x = u / tau
    e = np.exp(x - x.max())
    return e / e.sum()


def numpy_iteration(V, n, tau, L, B, W, S0, itr):
    """One iteration of the reference generator (docs/reference.md 1.1), in numpy."""
    u0 = np.random.default_rng(S0).random(V) / tau
    p0 = np.exp(u0 - u0.max())
    p0 /= p0.sum()
    Bw, base = B // W, S0 + itr * L * W
    out = np.zeros((B, L), np.int64)
    for w in range(W):
        seqs = out[w * Bw:(w + 1) * Bw]
        seqs[:, 0] = np.random.default_rng(base + w).choice(V, size=Bw, p=p0)
        for i in range(1, L):
            g = np.random.default_rng(base + W * i + w)
            k = min(i, n)
            P = np.stack([numpy_row(seqs[b, i - k:i], V, tau, S0) for b in range(Bw)])
            seqs[:, i] = g.multinomial(1, P).argmax(axis=1)
    return out


def test_markov_chain_rows_follow_the_numpy_rule():
    chain = synthrl.MarkovChain(states=100)
    for x in [0, 7, 99]:
        p = chain.transition_row([x])
        np.testing.assert_allclose(p, numpy_row([x], 100, 1.0, 666), rtol=1e-14)
        u = np.random.default_rng(x + 1 + 666).random(100)  # the brief's rule for n = 1
        np.testing.assert_allclose(p, np.exp(u) / np.exp(u).sum(), rtol=1e-12)
    chain = synthrl.MarkovChain(states=12, order=3, temperature=0.3, seed=5)
    np.testing.assert_allclose(chain.transition_row([3, 1]), numpy_row([3, 1], 12, 0.3, 5),
                               rtol=1e-14)


@pytest.mark.parametrize("V,n,tau,L,B,W", [(10, 1, 1.0, 16, 8, 4), (7, 2, 0.5, 12, 6, 3)])
def test_markov_chain_tokens_equal_the_numpy_reference(V, n, tau, L, B, W):
    chain = synthrl.MarkovChain(states=V, order=n, temperature=tau, length=L, batch=B, streams=W)
    streamed = chain.next(2 * B)
    for itr in range(2):
        want = numpy_iteration(V, n, tau, L, B, W, 666, itr)
        np.testing.assert_array_equal(chain.generate_iteration(itr), want)
        np.testing.assert_array_equal(streamed[itr * B:(itr + 1) * B], want)


def test_streaming_seek_threads_and_fast_mode():
    cfg = synthrl.MarkovChainConfig(states=50, length=32, batch=16, streams=4)
    chain = synthrl.MarkovChain(cfg)
    a = chain.next(40)
    assert chain.position == 40
    chain.seek(10)
    np.testing.assert_array_equal(chain.next(5), a[10:15])
    two = synthrl.MarkovChain(cfg, threads=2)
    np.testing.assert_array_equal(two.next(40), a)
    fast = synthrl.MarkovChain(cfg, fast=True)
    assert fast.fast and not chain.fast
    f = fast.next(40)
    assert f.min() >= 0 and f.max() < 50 and not np.array_equal(f, a)
    np.testing.assert_array_equal(synthrl.MarkovChain(cfg, fast=True, threads=2).next(40), f)
    batches = list(chain.batches(8, count=3))
    assert len(batches) == 3 and all(x.shape == (8, 32) for x in batches)


def test_iid_tokens_and_maps_equal_the_goldens():
    n_iid = n_map = 0
    for b in read_blocks("iid.txt"):
        v = b["values"]
        if b["kind"] == "iid":
            cfg = synthrl.IidTokensConfig(states=int(v["states"]), streams=int(v["streams"]),
                                          batch=int(v["batch"]), length=int(v["length"]),
                                          seed=int(v["seed"]))
            if v["distribution"] == "softmax":
                cfg.distribution = synthrl.IidDistribution.softmax
                cfg.temperature = float(v["temperature"])
            check_ids(iterations(synthrl.IidTokens(cfg), v), b)
            n_iid += 1
        elif b["kind"] == "mapping":
            want = [int(x) for x in v["map"].split()]
            m = synthrl.make_token_map(int(v["states"]), int(v["target_states"]), int(v["seed"]))
            assert m.tolist() == want
            task = synthrl.MappingTask(states=int(v["states"]), length=8, batch=8, streams=8,
                                       target_states=int(v["target_states"]),
                                       map_seed=int(v["seed"]))
            x, y = task.next(4)
            np.testing.assert_array_equal(y, np.asarray(want)[x])
            np.testing.assert_array_equal(task.map, want)
            n_map += 1
    assert (n_iid, n_map) == (9, 3)
    x, y = synthrl.IdentityTask(states=20, length=8, batch=8, streams=8).next(3)
    np.testing.assert_array_equal(x, y)


def test_mdp_iid_transitions_and_tables_equal_the_goldens():
    counts = {"mdp": 0, "iid_transitions": 0, "tables": 0, "pair_mapping": 0}
    for b in read_blocks("mdp.txt"):
        v = b["values"]
        if b["kind"] == "mdp":
            mdp = synthrl.SyntheticMdp(
                states=int(v["states"]), actions=int(v["actions"]),
                trajectories=int(v["trajectories"]), length=int(v["length"]),
                policy_temperature=float(v["policy_temperature"]),
                transition_temperature=float(v["transition_temperature"]),
                start=synthrl.MdpStart.fixed if v["start"] == "fixed" else synthrl.MdpStart.random)
            s, a, s2 = mdp.generate()
            for r, row in enumerate(b["rows"]):
                assert [s[r], a[r], s2[r]] == row
            triples = np.stack([s, a, s2], axis=1)
            assert int(triples.astype(np.int64).sum()) == int(v["sum"])
            assert fnv1a(triples) == int(v["fnv"])
            mdp.seek(0)
            np.testing.assert_array_equal(mdp.next(len(s))[2], s2)
        elif b["kind"] == "iid_transitions":
            g = synthrl.IidTransitions(states=int(v["states"]), actions=int(v["actions"]),
                                       count=int(v["count"]), seed=int(v["seed"]))
            triples = np.stack([g.states, g.actions, g.next_states], axis=1)
            for r, row in enumerate(b["rows"]):
                assert triples[r].tolist() == row
            assert int(triples.astype(np.int64).sum()) == int(v["sum"])
            assert fnv1a(triples) == int(v["fnv"])
        elif b["kind"] == "tables":
            t = synthrl.IndexTables(int(v["states"]), int(v["actions"]), int(v["state_dim"]),
                                    int(v["action_dim"]), int(v["seed"]))
            for key, rest in b["lines"]:
                if key in ("state_row", "action_row"):
                    bits = [int(x) for x in rest.split()]
                    table = t.states if key == "state_row" else t.actions
                    assert table[bits[0]].view(np.uint32).tolist() == bits[1:]
            assert math.isclose(t.states.astype(np.float64).sum(), float(v["state_sum"]),
                                rel_tol=1e-12)
        elif b["kind"] == "pair_mapping":
            want = [int(x) for x in v["map"].split()]
            assert synthrl.make_pair_map(int(v["states"]), int(v["actions"]),
                                         int(v["seed"])).tolist() == want
        else:
            continue
        counts[b["kind"]] += 1
    assert counts == {"mdp": 14, "iid_transitions": 2, "tables": 3, "pair_mapping": 1}


def test_transition_tasks():
    ident = synthrl.IdentityTransitions(states=5, actions=4, count=100, seed=3)
    s, a, _ = ident.next(50)
    ts, ta = ident.targets(s, a)
    np.testing.assert_array_equal(ts, s)
    np.testing.assert_array_equal(ta, a)
    mapping = synthrl.MappingTransitions(states=5, actions=4, count=100, seed=3)
    s, a, _ = mapping.next(50)
    ts, ta = mapping.targets(s, a)
    m = synthrl.make_pair_map(5, 4, 3)
    np.testing.assert_array_equal(ts * 4 + ta, m[s * 4 + a])


def test_rngs_equal_the_random_goldens():
    g = read_random_golden()
    for seed in [0, 42, 666]:
        rs = synthrl.RandomState(seed)
        assert rs.rand(40).tolist() == [float(x) for x in g[f"rs_rand_{seed}"]]
        for high in [3, 100, 2**32 + 1, 2**62]:
            rs = synthrl.RandomState(seed)
            want = [int(x) for x in g[f"rs_randint_{seed}_{high}"]]
            assert rs.randint(high, size=25).tolist() == want
        rs = synthrl.RandomState(seed)
        perm = np.concatenate([rs.permutation(10), rs.permutation(300)])
        assert perm.tolist() == [int(x) for x in g[f"rs_perm_{seed}"]]
        rs = synthrl.RandomState(seed)
        want = [float(x) for x in g[f"rs_normal_{seed}"]]
        assert [rs.standard_normal() for _ in range(41)] == want
        want = [float(x) for x in g[f"gen_random_{seed}"]]
        assert synthrl.Generator(seed).random(30).tolist() == want
        for lo, hi in [(0, 100), (-7, 993), (0, 2**32 + 1), (-2**63, 2**63 - 1)]:
            got = synthrl.Generator(seed).integers(lo, hi, size=25).tolist()
            assert got == [int(x) for x in g[f"gen_integers_{seed}_{lo}_{hi}"]]


def test_loss_floors_equal_the_goldens():
    chain = synthrl.MarkovChain()
    floor = synthrl.next_token_floor(chain, 1024)
    assert round(floor.loss, 4) == 4.5648  # the paper's chain (synthetic/next_token_floor.hpp)
    assert round(floor.unigram_loss, 4) == 4.6048
    assert floor.position_entropy.shape == (1023,)
    assert math.isclose(floor.position_entropy.mean(), floor.loss, rel_tol=1e-12)
    blocks = [b for b in read_blocks("floors.txt")]
    assert blocks
    checked = 0
    for b in blocks:
        v = b["values"]
        if b["kind"] != "mc_floor":
            continue
        c = synthrl.MarkovChain(states=int(v["states"]), order=int(v["order"]),
                                temperature=float(v["temperature"]), seed=int(v["seed"]))
        f = synthrl.next_token_floor(c, int(v["length"]))
        assert math.isclose(f.loss, float(v["loss"]), rel_tol=1e-10)
        assert math.isclose(f.unigram_loss, float(v["unigram_loss"]), rel_tol=1e-10)
        np.testing.assert_allclose(f.position_entropy,
                                   [float(x) for x in v["position_entropy"].split()], rtol=1e-10)
        st = synthrl.stationary_entropy(c)
        assert math.isclose(st.entropy_rate, float(v["entropy_rate"]), rel_tol=1e-10)
        assert math.isclose(st.marginal_entropy, float(v["marginal_entropy"]), rel_tol=1e-10)
        checked += 1
    assert checked == 8
    st = synthrl.stationary_entropy(synthrl.MarkovChain(states=10))
    assert math.isclose(st.distribution.sum(), 1.0, rel_tol=1e-12)
    mdp = synthrl.SyntheticMdp(states=6, actions=3, trajectories=20, length=20)
    s, a, s2 = mdp.generate()
    tables = synthrl.IndexTables(6, 3, 4, 2)
    model = synthrl.forward_dynamics_floor(mdp, tables.states, s, a)
    data = synthrl.empirical_forward_dynamics_floor(tables.states, 3, s, a, s2)
    assert 0 < model.floor < model.constant_loss
    assert 0 <= data.floor < data.constant_loss and data.weight == len(s)
    counts = synthrl.pair_counts(s, a, 6, 3)
    assert counts.sum() == len(s)
    by_weights = synthrl.forward_dynamics_floor(mdp, tables.states, weights=counts)
    assert math.isclose(by_weights.floor, model.floor, rel_tol=1e-12)
