"""Arrays are views (no copy) where the module's docs say so: generated batches own their C++
buffer through a capsule, next(out=) fills the caller's array, Dataset and table arrays are
read-only views of the C++ storage."""
import numpy as np
import pytest

import synthrl


def owns_cpp_buffer(a):
    """The array does not own its data; its base is the capsule holding the C++ buffer."""
    return (not a.flags.owndata) and type(a.base).__name__ == "PyCapsule" and a.flags.c_contiguous


def test_generated_batches_own_their_cpp_buffer():
    chain = synthrl.MarkovChain(states=20, length=16, batch=8, streams=4)
    a, b = chain.next(8), chain.next(8)
    assert owns_cpp_buffer(a) and owns_cpp_buffer(b)
    assert a.dtype == np.int32 and a.flags.writeable
    assert not np.shares_memory(a, b)
    assert owns_cpp_buffer(chain.generate_iteration(0))
    x, y = synthrl.MappingTask(states=10, length=8, batch=8, streams=8).next(2)
    assert owns_cpp_buffer(x) and owns_cpp_buffer(y)
    s, act, s2 = synthrl.SyntheticMdp(states=5, actions=5, trajectories=4, length=5).next(10)
    assert owns_cpp_buffer(s) and owns_cpp_buffer(act) and owns_cpp_buffer(s2)
    del chain
    assert a.sum() >= 0  # the buffer outlives the generator


def test_next_fills_the_callers_array_in_place():
    chain = synthrl.MarkovChain(states=20, length=16, batch=8, streams=4)
    buf = np.full((8, 16), -1, dtype=np.int32)
    out = chain.next(out=buf)
    assert out is buf and (buf >= 0).all()
    chain.seek(0)
    np.testing.assert_array_equal(chain.next(8), buf)
    with pytest.raises(ValueError, match="out dtype"):
        chain.next(out=np.zeros((8, 16), dtype=np.int64))
    with pytest.raises(ValueError, match="out shape"):
        chain.next(out=np.zeros((8, 15), dtype=np.int32))
    with pytest.raises(ValueError, match="C-contiguous"):
        chain.next(out=np.zeros((16, 8), dtype=np.int32).T)


def test_generator_and_table_arrays_are_read_only_views():
    chain = synthrl.MarkovChain(states=30)
    p0 = chain.initial_distribution
    assert np.shares_memory(p0, chain.initial_distribution)
    assert not p0.flags.writeable and p0.base is not None
    iid = synthrl.IidTransitions(states=5, actions=3, count=50)
    assert np.shares_memory(iid.states, iid.states)
    assert not iid.next_states.flags.writeable
    t = synthrl.IndexTables(10, 4, 3, 2)
    assert np.shares_memory(t.states, t.states) and not t.actions.flags.writeable
    with pytest.raises(ValueError):
        t.states[0, 0] = 1.0


def test_dataset_arrays_are_views():
    obs = np.random.default_rng(0).normal(size=(30, 3)).astype(np.float32)
    ds = synthrl.Dataset(obs, np.zeros((30, 1), np.float32), np.ones(30, np.float32),
                         np.arange(30) % 10 == 9)
    for name in ["observations", "actions", "rewards", "terminals", "timeouts"]:
        a, b = getattr(ds, name), getattr(ds, name)
        assert np.shares_memory(a, b), name
        assert not a.flags.writeable and not a.flags.owndata, name
    np.testing.assert_array_equal(ds.observations, obs)
    assert not np.shares_memory(ds.observations, obs)  # built once: one copy into C++ storage
    assert ds.terminals.dtype == np.bool_ and ds.terminals.sum() == 3
    assert len(ds.episodes) == 3 and ds.episodes[0].length == 10
    np.testing.assert_array_equal(ds.episode_returns(), [10.0, 10.0, 10.0])
    rtg = ds.returns_to_go()
    assert rtg[0] == 10.0 and rtg[9] == 1.0
    q = ds.qlearning_dataset()
    np.testing.assert_array_equal(q["next_observations"][0], obs[1])
    assert len(q["rewards"]) == 29
    obs_view = ds.observations
    del ds
    assert obs_view.shape == (30, 3) and float(obs_view[0, 0]) == float(obs[0, 0])


def test_torch_views_share_memory():
    torch = pytest.importorskip("torch")
    batch = synthrl.MarkovChain(states=20, length=16, batch=8, streams=4).next(8)
    t = torch.from_numpy(batch)
    assert t.data_ptr() == batch.ctypes.data
    t[0, 0] = 5
    assert batch[0, 0] == 5
