"""The parameter schemas: one truth for defaults, params files, typed configs and runtime sets."""
import dataclasses
from pathlib import Path

from ppts_teleop.core.controller_practical import PracticalConfig
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params import remote
from ppts_teleop.core.params.remote import controller_dict, RemoteConfig, SCHEMA
from ppts_teleop.core.params.schema import flatten_sections, param, Schema, section
from ppts_teleop.core.remote_loop import RemoteLoop, RUNTIME
from ppts_teleop.core.teleop_pipeline import TeleopPipeline
from ppts_teleop.tools.params_files import differences, SCHEMAS
from ppts_teleop.tools.replay import pipeline_params

import pytest

from test_teleop_pipeline import operator_samples

import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config'


@pytest.mark.parametrize('name', sorted(SCHEMAS))
def test_installed_params_files_equal_the_schemas(name):
    """Each config/*.yaml lists every parameter with its schema default (and nothing else)."""
    assert differences(CONFIG / name) == []


def test_the_demos_remote_overlay_is_valid_on_top_of_remote_yaml():
    """config/remote_demo.yaml names remote parameters only, and with remote.yaml builds."""
    from ppts_teleop.core.params.schema import read_params_file
    overlay = read_params_file(CONFIG / 'remote_demo.yaml', SCHEMA.node)
    assert overlay and set(overlay) <= set(SCHEMA.by_name)
    config = SCHEMA.build({**read_params_file(CONFIG / 'remote.yaml', SCHEMA.node), **overlay})
    assert config.trigger.kind == 'dynamic'
    assert (config.controller.budget1, config.controller.budget2) == (0.055, 0.165)


def test_a_default_that_disagrees_with_the_file_is_found(tmp_path):
    """The check fails when a default in the file and in the schema differ, or a name is old."""
    text = (CONFIG / 'remote.yaml').read_text().replace('budget1: 0.1', 'budget1: 0.5')
    (tmp_path / 'remote.yaml').write_text(text + '    eps: 0.028\n')
    found = differences(tmp_path / 'remote.yaml')
    assert 'controller.budget1: 0.5 in the file, 0.1 in the schema' in found
    assert 'eps: not in the schema' in found


def test_remote_yaml_is_the_generated_one():
    """config/remote.yaml is what the schema generates (below its header comment)."""
    text = (CONFIG / 'remote.yaml').read_text()
    body = text[text.index('remote:'):]
    assert body == SCHEMA.to_yaml()
    data = yaml.safe_load(SCHEMA.to_yaml())['remote']['ros__parameters']
    assert SCHEMA.build(flatten_sections(data)) == RemoteConfig()


def test_practical_yaml_holds_the_practical_config_defaults():
    """config/controller_practical.yaml documents PracticalConfig's own defaults exactly."""
    assert PracticalConfig.from_yaml(CONFIG / 'controller_practical.yaml') == PracticalConfig()


def test_remote_controller_fields_default_to_practical_config():
    """Fields the remote does not choose take PracticalConfig's defaults; its own are listed."""
    built = PracticalConfig.from_dict(controller_dict(RemoteConfig()))
    own = {'eps', 'budget1', 'budget2', 'initial_error_bound', 'dt', 'delta_kc'}
    for f in dataclasses.fields(PracticalConfig):
        if f.name not in own and f.name != 'alpha':
            assert getattr(built, f.name) == getattr(PracticalConfig(), f.name), f.name
    assert (built.eps, built.budget1, built.budget2) == (0.01, 0.1, 0.3)


def test_nested_names_and_typed_values():
    """Nested sections become dotted names; lists become tuples, ints floats where declared."""
    names = SCHEMA.by_name
    assert {'controller.budget1', 'trigger.kind', 'trigger.dynamic.lambda', 'reference.omega',
            'workspace.scale'} <= set(names)
    config = SCHEMA.build({'trigger.beta': [1, 2], 'workspace.scale': 2,
                           'trigger.dynamic.lambda': 10.0})
    assert config.trigger.beta == (1.0, 2.0) and isinstance(config.workspace.scale, float)
    assert config.trigger.dynamic.lam == 10.0
    assert SCHEMA.values(config)['trigger.dynamic.lambda'] == 10.0


@pytest.mark.parametrize('values, reason', [
    ({'controller.budget1': 0.5}, 'budget1 must be below budget2'),
    ({'controller.T': 0.0}, 'controller.T must be >= 0.001'),
    ({'trigger.kind': 'sometimes'}, 'trigger.kind must be one of'),
    ({'trigger.gamma': [0.1, 0.0]}, 'trigger.gamma must be > 0'),
    ({'workspace.yaw': float('nan')}, 'must be finite'),
    ({'budget1': 0.2}, 'unknown parameters'),
])
def test_invalid_values_are_refused_with_a_reason(values, reason):
    with pytest.raises(ConfigError, match=reason):
        SCHEMA.build(values)
    assert reason in SCHEMA.problem(values)


def test_every_settable_remote_parameter_is_applied_at_runtime():
    """A parameter that is not read-only is one RemoteLoop.reconfigure applies."""
    settable = [spec.name for spec in SCHEMA.params if not spec.read_only]
    assert settable and all(name.startswith(RUNTIME) for name in settable)
    assert all(spec.read_only for spec in SCHEMA.params if spec.name.startswith('controller.'))
    for schema in SCHEMAS.values():
        assert all(spec.description for spec in schema.params)


def test_reconfigure_acts_as_building_with_the_new_config():
    """A trigger set applied by reconfigure gives the run a config built with it gives."""
    master, relay, config, sim = pipeline_params(CONFIG)
    periodic = SCHEMA.build({**SCHEMA.values(config), 'trigger.kind': 'periodic'})
    samples = operator_samples(1.0)
    built = TeleopPipeline(master, relay, periodic, sim).run(samples, t_end=1.5)
    pipeline = TeleopPipeline(master, relay, config, sim)
    assert pipeline.remote.reconfigure(periodic) == ['trigger']
    set_at_runtime = pipeline.run(samples, t_end=1.5)
    assert (set_at_runtime.u == built.u).all()
    # Periodic: a command every control period, against fewer with the static trigger.
    s = set_at_runtime.summary
    assert s['commands_sent'] == s['control_periods'] > 0
    static = TeleopPipeline(master, relay, config, sim).run(samples, t_end=1.5).summary
    assert static['commands_sent'] < 0.8 * static['control_periods']


def test_reconfigure_keeps_the_held_command_and_replaces_timeouts():
    """The rebuilt trigger holds the last command; the watchdog takes the new timeouts."""
    loop = RemoteLoop(RemoteConfig())
    loop.trigger.u[:] = [1.0, -2.0]
    new = SCHEMA.build({'trigger.beta': [0.5, 0.5], 'watchdog.feedback_timeout': 0.1,
                        'workspace.scale': 2.0})
    assert loop.reconfigure(new) == ['trigger', 'watchdog', 'workspace']
    assert loop.trigger.u.tolist() == [1.0, -2.0]
    assert loop.watchdog.config.feedback_timeout == 0.1 and loop.wmap.scale == 2.0
    assert loop.summary()['trigger_beta'] == [0.5, 0.5]


def test_a_schema_needs_defaults_and_makes_nested_yaml():
    """A small schema: nesting, the generated YAML and a field without a default."""
    @dataclasses.dataclass(frozen=True)
    class Inner:
        gain: float = param(1.5, 'a gain', lo=0.0)

    @dataclasses.dataclass(frozen=True)
    class Outer:
        inner: Inner = section(Inner)
        name: str = param('x', 'a name', read_only=True)

    schema = Schema(Outer, 'toy')
    assert schema.defaults() == {'inner.gain': 1.5, 'name': 'x'}
    assert yaml.safe_load(schema.to_yaml()) == {
        'toy': {'ros__parameters': {'inner': {'gain': 1.5}, 'name': 'x'}}}

    @dataclasses.dataclass(frozen=True)
    class Bad:
        x: float = dataclasses.field(default=dataclasses.MISSING,
                                     metadata={'param': {'description': '', 'name': None}})
    with pytest.raises(ConfigError, match='needs a default'):
        Schema(Bad, 'bad')
    assert remote.SCHEMA is SCHEMA
