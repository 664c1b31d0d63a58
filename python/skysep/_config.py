"""Keyword arguments of the environments turned into skysep config overrides."""

import numbers

from . import _core

OBSERVATIONS = ("rel-fnn", "abs-fnn", "rel-transformer", "abs-transformer", "rel-gru")
PROFILES = ("paper", "atcenv")


def _value_text(key, value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise _core.Error(f"set[{key!r}] = {value!r}: must be a bool, a number or a string")


def overrides(profile, num_aircraft, max_cycles, set):
    """The 'env.field=value' list for skysep._core.Engine; raises ValueError/TypeError."""
    if profile not in PROFILES:
        raise _core.Error(f"profile = {profile!r}: must be one of {', '.join(PROFILES)}")
    out = [f"env.profile={profile}"]
    if isinstance(num_aircraft, (tuple, list)):
        if len(num_aircraft) != 2 or not all(isinstance(n, numbers.Integral) for n in num_aircraft):
            raise _core.Error(f"num_aircraft = {num_aircraft!r}: must be an int or a (min, max) pair of ints")
        lo, hi = (int(n) for n in num_aircraft)
        out += [f"env.num_aircraft_min={lo}", f"env.num_aircraft_max={hi}", f"env.num_aircraft={hi}"]
    elif isinstance(num_aircraft, numbers.Integral) and not isinstance(num_aircraft, bool):
        out.append(f"env.num_aircraft={int(num_aircraft)}")
    else:
        raise _core.Error(f"num_aircraft = {num_aircraft!r}: must be an int or a (min, max) pair of ints")
    if max_cycles is not None:
        if not isinstance(max_cycles, numbers.Integral) or isinstance(max_cycles, bool):
            raise _core.Error(f"max_cycles = {max_cycles!r}: must be an int (steps per episode)")
        out.append(f"env.episode_steps={int(max_cycles)}")
    for key, value in (set or {}).items():
        if not isinstance(key, str):
            raise _core.Error(f"set: key {key!r} must be a string such as 'env.separation_m'")
        out.append(f"{key}={_value_text(key, value)}")
    return out


def check_observation(observation):
    if observation not in OBSERVATIONS:
        raise _core.Error(f"observation = {observation!r}: must be one of {', '.join(OBSERVATIONS)}")
