"""docs/node.md stays true: every parameter with its type, default and range; every reason."""

from drone_risk_ros import read_scenario_dict
from drone_risk_ros.ros import params as node_params
from drone_risk_ros.tracking.input_guard import REASONS
from node_harness import ROOT
import pytest

DOC = (ROOT / 'docs' / 'node.md').read_text()
KINDS = {node_params.DOUBLE: 'double', node_params.INTEGER: 'int', node_params.STRING: 'string',
         node_params.BOOL: 'bool', node_params.VECTOR3: 'double[3]',
         node_params.MATRIX3: 'double[9]'}
DEFAULTS = node_params.parameter_defaults(read_scenario_dict({}))


def _text(value) -> str:
    if value is None:
        return 'unset'
    if isinstance(value, str):
        return f'`{value}`' if value else "`''`"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f'{value:g}'
    if isinstance(value, list):
        return '[' + ', '.join(_text(v) for v in value) + ']'
    return str(value)


def _row(spec: node_params.Spec) -> str:
    d = node_params.descriptor(spec)
    constraints = '; '.join(c for c in (d.additional_constraints,
                                        'read-only' if spec.read_only else '') if c)
    return (f'| `{spec.name}` | {KINDS[spec.kind]} | {_text(DEFAULTS[spec.name])} | '
            f'{constraints or "-"} | {spec.description} |')


@pytest.mark.parametrize('spec', node_params.ALL_SPECS, ids=lambda s: s.name)
def test_every_parameter_is_in_a_table_as_declared(spec):
    assert _row(spec) in DOC.splitlines(), f'docs/node.md: write the row\n{_row(spec)}'


def test_no_table_row_for_a_parameter_that_does_not_exist():
    names = {s.name for s in node_params.ALL_SPECS}
    rows = [line.split('|') for line in DOC.splitlines() if line.startswith('| `')]
    params = [cells for cells in rows if len(cells) == 7 and cells[2].strip() in KINDS.values()]
    assert len(params) == len(names)
    for cells in params:
        assert cells[1].strip(' `') in names, cells


@pytest.mark.parametrize('reason', REASONS)
def test_every_refusal_reason_is_explained(reason):
    assert f'| `{reason}` |' in DOC, reason
