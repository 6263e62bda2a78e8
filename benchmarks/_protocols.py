"""The project's learning protocols on the papers' systems, shared by the benchmarks.

Each function returns the data of one seed (a fresh data set per seed):
``benchmarks/dynamic_models.py`` learns them with the papers' settings and
``benchmarks/real_data.py`` with noise and symid's defaults.
"""

from __future__ import annotations

DRONE_NOISE = (0.01, 0.01, 0.01, 0.002, 0.002, 0.002)  # m/s and rad, chosen
DRONE_TESTS = ("square", "test-pitch", "test-roll")


def turtlebot_data(seed: int):
    """TurtleBot protocol (actuator lag + noise): 1 train, 1 validation, 3 test sequences."""
    from symid.systems import make

    data = make("mobile-robot").collect("turtlebot", seed=seed)
    return data.split((1, 1, 3), seed=seed)


def pendulum_data(seed: int, noise_std=0.0):
    """5 s of random input (100 samples) to train; five fresh 5-s random-input logs to test."""
    from symid.systems import make

    pendulum = make("pendulum")
    train = pendulum.collect("random-5s", seed=seed, noise_std=noise_std)
    test = pendulum.collect("random", seed=seed + 1000, duration=5.0, n_sequences=5,
                            noise_std=noise_std)
    return train, test


def hopper_data(seed: int, noise_std: float = 0.0):
    """10 s (500 samples) of random spring input to train; two fresh 10-s logs to test."""
    from symid.systems import make

    hopper = make("hopper")
    train = hopper.collect("random", seed=seed, noise_std=noise_std)
    test = hopper.collect("random", seed=seed + 1000, n_sequences=2, noise_std=noise_std)
    return train, test


def drone_data(seed: int, noise_std=DRONE_NOISE):
    """One figure-8 flight to train; another, a square and two step tests to test."""
    from symid.systems import make

    drone = make("drone")
    train = drone.collect("figure8", seed=seed, noise_std=noise_std)
    tests = {"validation": drone.collect("figure8", seed=seed + 1000, noise_std=noise_std)}
    for i, name in enumerate(DRONE_TESTS):
        tests[name] = drone.collect(name, seed=seed + 2000 + i, noise_std=noise_std)
    return train, tests


def magman_data(seed: int, noise_std=0.0):
    """The sparse coil-3 training set; settle runs of coils 3 (validation), 1, 2, 4."""
    from symid.systems import make

    magman = make("magman")
    train = magman.collect("training", seed=seed, noise_std=noise_std)
    tests = {"validation": magman.collect("settle", seed=seed + 1000, coil=3,
                                          noise_std=noise_std)}
    for coil in (1, 2, 4):
        tests[f"coil {coil}"] = magman.collect("settle", seed=seed + 2000 + coil, coil=coil,
                                               noise_std=noise_std)
    return train, tests
