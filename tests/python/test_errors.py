"""Errors become Python exceptions with the library's messages (core/error.hpp): InvalidArgument
and OutOfRange -> ValueError, IoError -> OSError, the others -> RuntimeError."""
import subprocess

import numpy as np
import pytest

import synthrl
from conftest import PROGRAM


def test_invalid_argument_is_a_value_error_with_the_message():
    with pytest.raises(ValueError) as e:
        synthrl.MarkovChain(states=0)
    assert str(e.value) == "MarkovChain::MarkovChain: states (got 0, expected in [1, 2^31-1])"
    with pytest.raises(ValueError) as e:
        synthrl.MarkovChain(batch=10, streams=8)
    assert str(e.value) == ("MarkovChain::MarkovChain: batch (got 10, expected a positive "
                            "multiple of streams (8))")
    with pytest.raises(ValueError) as e:
        synthrl.normalized_score(1.0, "nosuchtask")
    assert str(e.value).startswith("reference_scores: environment or dataset name (got nosuchtask,")


def test_out_of_range_is_a_value_error_with_the_message():
    with pytest.raises(ValueError) as e:
        synthrl.MarkovChain(states=10).transition_row([10])
    assert str(e.value) == "MarkovChain::transition_row: token (got 10, expected in [0, states))"
    with pytest.raises(ValueError) as e:
        synthrl.IndexTables(4, 2, 3, 1).state_vectors(np.array([4]))
    assert str(e.value) == "IndexTables::state_vectors: id (got 4, expected in [0, 4))"


def test_logic_and_data_errors_are_runtime_errors():
    env = synthrl.Env("pendulum")
    with pytest.raises(RuntimeError) as e:
        env.step(np.zeros(1))
    assert str(e.value) == "Pendulum::step: step() called before reset() or after the episode ended"
    obs = np.zeros((4, 2), np.float32)
    obs[2, 1] = np.nan
    with pytest.raises(RuntimeError) as e:
        synthrl.Dataset(obs, np.zeros((4, 1), np.float32), np.zeros(4, np.float32), np.zeros(4))
    assert "Dataset::Dataset: observations" in str(e.value) and "nan" in str(e.value)


@pytest.mark.skipif(not synthrl.have_hdf5, reason="needs HDF5")
def test_io_errors_are_os_errors_and_messages_match_the_program(tmp_path):
    missing = tmp_path / "missing.h5"
    with pytest.raises(OSError) as e:
        synthrl.read_d4rl(str(missing))
    assert str(e.value) == f"h5::File::open: no such file '{missing}'"
    with pytest.raises(OSError) as e:
        synthrl.write_d4rl(str(tmp_path / "no" / "dir.h5"), synthrl.collect_dataset(
            "pendulum", "random", transitions=10)[0])
    assert str(e.value).startswith("AtomicFile::AtomicFile: cannot create a temporary file")
    bad = tmp_path / "broken.h5"
    bad.write_text("not an HDF5 file\n")
    with pytest.raises(RuntimeError) as e:  # a DataError
        synthrl.load_dataset(str(bad))
    assert str(e.value) == f"h5::File::open: not an HDF5 file '{bad}'"
    if PROGRAM:
        r = subprocess.run([PROGRAM, "--quiet", "dataset", "convert", str(bad),
                            str(tmp_path / "o.h5")], capture_output=True, text=True)
        assert r.returncode == 1
        assert r.stderr.strip() == "synthrl: error: " + str(e.value)


def test_unknown_fields_are_type_errors():
    with pytest.raises(TypeError, match="unexpected keyword argument 'nosuch'"):
        synthrl.MarkovChainConfig(nosuch=1)
    with pytest.raises(TypeError, match="nosuch"):
        synthrl.MarkovChain(nosuch=1)
