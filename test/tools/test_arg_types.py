"""The command lines' number types: what each accepts, and the one message it refuses with."""

import argparse

from drone_risk_ros.tools import arg_types, cli, demo
import pytest


@pytest.mark.parametrize(('parse', 'text', 'value'), [
    (arg_types.positive, '2.5', 2.5),
    (arg_types.positive, '1e-9', 1e-9),
    (arg_types.non_negative, '0', 0.0),
    (arg_types.non_negative, ' 3 ', 3.0),
    (arg_types.non_negative_integer, '0', 0),
    (arg_types.non_negative_integer, '42', 42),
])
def test_accepts(parse, text: str, value: float) -> None:
    got = parse(text)
    assert got == value and type(got) is type(value)


#: Each parser, the kind it names when it refuses, and texts it must refuse.
REFUSED = {
    arg_types.positive: ('a positive number', ['0', '-1', 'inf', 'nan', 'fast']),
    arg_types.non_negative: ('a non-negative number', ['-0.5', '-inf', 'nan', '']),
    arg_types.non_negative_integer: ('a non-negative integer', ['-1', '1.5', 'seed']),
}


@pytest.mark.parametrize(('parse', 'text', 'kind'), [
    (parse, text, kind) for parse, (kind, texts) in REFUSED.items() for text in texts])
def test_refuses(parse, text: str, kind: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError) as caught:
        parse(text)
    assert str(caught.value) == f'must be {kind} (got {text!r})'


@pytest.mark.parametrize('argv', [['--rate', '0'], ['--timeout', 'inf']])
def test_demo_refuses_like_the_others(argv: list, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stopped:
        demo.build_parser().parse_args(argv)
    assert stopped.value.code == 2
    assert f'{argv[0]}: must be a positive number (got {argv[1]!r})' in capsys.readouterr().err


def test_cli_max_z_refuses_like_the_others(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(['validate', 'x.yaml', '--max-z', 'nan']) == 2
    assert "--max-z: must be a positive number (got 'nan')" in capsys.readouterr().err
