"""The command line the bench scripts share: positional arguments, then
`--hexsort PATH` (default build/hexsort) anywhere, then `-- OPTIONS` passed on
to every `hexsort analyze`."""
import sys


def take(args, name, default, convert=str, what="a value"):
    """The value after option `name` in the list `args`, converted, with both
    removed from `args`; `default` when `name` is not there. Exits with a
    one-line message when the value is missing or does not convert."""
    if name not in args:
        return default
    i = args.index(name)
    if i + 1 >= len(args):
        sys.exit(f"{name} needs {what}")
    value = args[i + 1]
    del args[i:i + 2]
    try:
        return convert(value)
    except ValueError:
        sys.exit(f"{name}: not {what}: {value}")


def parse(argv):
    """(positional arguments, hexsort binary, extra analyze options) of argv."""
    args = list(argv)
    extra = []
    if "--" in args:
        i = args.index("--")
        args, extra = args[:i], args[i + 1:]
    binary = take(args, "--hexsort", "build/hexsort", what="a path")
    return args, binary, extra
