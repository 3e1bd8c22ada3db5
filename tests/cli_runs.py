"""The command line run in the test process (``cli.main``), shared by the tests that do not
need a subprocess (test_cli.py keeps those)."""
from uturn_ocp import cli


def run_cli(args, capsys) -> tuple[int, str, str]:
    """The command line in this process: (exit code, stdout, stderr)."""
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err
