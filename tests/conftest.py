"""Session-wide guards of the test suite."""
import resource

# The suite peaks under 1 GiB of resident memory.  A ceiling on the address space turns a
# runaway allocation into a MemoryError in the test that made it, with its traceback, instead
# of the kernel killing the whole run with no word of where it was.
_CEILING = 12 * 2**30


def _cap_address_space():
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _CEILING if hard == resource.RLIM_INFINITY else min(_CEILING, hard)
    if soft == resource.RLIM_INFINITY or soft > limit:
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


_cap_address_space()
