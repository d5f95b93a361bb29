"""Long calls release the GIL: another Python thread runs while they do."""
import threading
import time

import trajcat


def test_a_thread_runs_while_a_dataset_loads(g1):
    ticks = []
    done = threading.Event()

    def counter():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=counter)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    for _ in range(3):
        trajcat.load_dataset(g1)  # 100 episodes: a few hundred ms in C++
    end = time.perf_counter()
    done.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # With the GIL held for the whole call the counter would stop; released, it keeps ticking.
    assert end - start > 0.05
    assert len(during) > 10, f"{len(during)} ticks in {end - start:.3f} s"
