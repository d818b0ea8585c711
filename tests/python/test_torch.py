"""A PyTorch user's loop consumes streamed token batches (torch from Debian): the batches become
tensors without a copy and a bigram model trained on them approaches the chain's loss floor."""
import math

import numpy as np
import pytest

import synthrl

torch = pytest.importorskip("torch")


def test_torch_training_loop_on_streamed_markov_batches():
    torch.manual_seed(0)
    V, L = 8, 64
    chain = synthrl.MarkovChain(states=V, length=L, temperature=0.2, batch=32, streams=8)
    floor = synthrl.next_token_floor(chain, L)
    model = torch.nn.Embedding(V, V)  # logits of the next token given the current one
    opt = torch.optim.Adam(model.parameters(), lr=0.1)
    losses = []
    for batch in chain.batches(32, count=60):
        x = torch.from_numpy(batch)  # shares the C++ buffer: no copy
        assert x.data_ptr() == batch.ctypes.data and x.dtype == torch.int32
        x = x.long()
        logits = model(x[:, :-1])
        loss = torch.nn.functional.cross_entropy(logits.reshape(-1, V), x[:, 1:].reshape(-1))
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert chain.position == 60 * 32
    assert losses[0] > math.log(V) - 0.5
    # A bigram model can reach the floor (n = 1) but not beat it by more than sampling noise.
    assert np.mean(losses[-10:]) < floor.loss + 0.1
    assert np.mean(losses[-10:]) > floor.loss - 0.1
    assert np.mean(losses[-10:]) < floor.unigram_loss - 0.2


def test_torch_dataloader_over_a_generator():
    class Stream(torch.utils.data.IterableDataset):
        def __iter__(self):
            chain = synthrl.MarkovChain(states=10, length=16, batch=8, streams=8)
            return (torch.from_numpy(b) for b in chain.batches(8, count=4))

    batches = list(torch.utils.data.DataLoader(Stream(), batch_size=None))
    assert len(batches) == 4 and batches[0].shape == (8, 16)
    want = synthrl.MarkovChain(states=10, length=16, batch=8, streams=8).next(32)
    np.testing.assert_array_equal(torch.cat(batches).numpy(), want)
