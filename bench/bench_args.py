"""The command line the bench scripts share: positional arguments, then
`--hexsort PATH` (default build/hexsort) anywhere, then `-- OPTIONS` passed on
to every `hexsort analyze`."""


def parse(argv):
    """(positional arguments, hexsort binary, extra analyze options) of argv."""
    args = list(argv)
    extra = []
    if "--" in args:
        i = args.index("--")
        args, extra = args[:i], args[i + 1:]
    binary = "build/hexsort"
    if "--hexsort" in args:
        i = args.index("--hexsort")
        binary = args[i + 1]
        del args[i:i + 2]
    return args, binary, extra
