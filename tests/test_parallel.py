"""Parallel jobs: every job once, results by index, identical on every executor."""
import math
import os

import pytest

from warehouse_ops.errors import InputError
from warehouse_ops.parallel import run_jobs


def square_with_pid(x):
    import torch
    return x * x, os.getpid(), torch.get_num_threads()


def test_local_pool_runs_each_job_once_in_workers_with_one_torch_thread():
    out = dict(run_jobs(square_with_pid, range(6), workers=2, progress=False))
    assert sorted(out) == list(range(6))
    assert [out[i][0] for i in range(6)] == [i * i for i in range(6)]
    assert os.getpid() not in {pid for _, pid, _ in out.values()}
    assert {threads for _, _, threads in out.values()} == {1}


def test_one_worker_runs_in_process():
    out = dict(run_jobs(square_with_pid, [3], workers=1, progress=False))
    assert out[0][:2] == (9, os.getpid())


def test_unknown_executor_is_input_error():
    with pytest.raises(InputError, match="--executor 'dask'"):
        list(run_jobs(square_with_pid, [1], executor="dask"))


def test_ray_gives_the_same_results_as_local():
    pytest.importorskip("ray")
    jobs = [3, 5, 7, 9]  # Ray workers import fn by module: a library function, not this test file's
    local = dict(run_jobs(math.factorial, jobs, workers=2, progress=False))
    assert dict(run_jobs(math.factorial, jobs, executor="ray", workers=2, progress=False)) == local


def test_local_ray_workers_run_at_the_callers_priority():
    pytest.importorskip("ray")
    assert {nice for _, nice in run_jobs(os.nice, [0, 0], executor="ray", workers=2, progress=False)} == {os.nice(0)}
