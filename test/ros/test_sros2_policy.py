"""
config/sros2/drone_risk_policy.xml: the SROS2 access policy of the node, held to two things.

The PyPI Fast DDS here is built without DDS security, so the policy cannot be enforced in
these tests; instead (a) its structure is checked against the rules of sros2's policy schema
(sros2/policy/schemas/policy.xsd, format version 0.2.0: element order and counts, required
attributes, ALLOW/DENY qualifiers), written out here because the schema is not shipped with
this package, and (b) its names, resolved as ``ros2 security create_permission`` resolves them
(relative to the profile's ``ns``, ``~`` to the node's name), are exactly the topics the running
node publishes and subscribes to and the services it serves (rclpy's graph queries).
"""

import time
import xml.etree.ElementTree as ET

from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import ROOT
from node_harness import wait_for
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node

POLICY = ROOT / 'config' / 'sros2' / 'drone_risk_policy.xml'
XML_BASE = '{http://www.w3.org/XML/1998/namespace}base'
QUALIFIERS = {'ALLOW', 'DENY'}
#: policy.xsd: each list of a profile, its item element and its rule attributes.
LISTS = {'topics': ('topic', {'publish', 'subscribe'}),
         'services': ('service', {'reply', 'request'}),
         'actions': ('action', {'call', 'execute'})}


def _tree() -> ET.Element:
    return ET.parse(POLICY).getroot()


def _children(element: ET.Element, allowed: set) -> list:
    tags = [child.tag for child in element]
    assert set(tags) <= allowed, f'<{element.tag}> may hold only {sorted(allowed)}: {tags}'
    return list(element)


def _attributes(element: ET.Element, required: set, optional: set = frozenset()) -> None:
    keys = set(element.attrib)
    assert required <= keys, f'<{element.tag}> lacks {sorted(required - keys)}'
    unknown = keys - required - optional
    assert not unknown, f'<{element.tag}>: unknown attributes {sorted(unknown)}'


def test_the_policy_follows_the_rules_of_the_sros2_policy_schema():
    policy = _tree()
    assert policy.tag == 'policy'
    _attributes(policy, {'version'})
    assert policy.get('version') == '0.2.0'         # sros2's POLICY_VERSION
    (contexts,) = _children(policy, {'contexts'})
    assert len(_children(contexts, {'context'})) >= 1
    for context in contexts:
        _attributes(context, {'path'})
        assert context.get('path').startswith('/'), 'an enclave path is absolute'
        assert len(_children(context, {'profiles'})) >= 1
        for profiles in context:
            _attributes(profiles, set(), {'type'})
            tags = [c.tag for c in _children(profiles, {'profile', 'metadata'})]
            # One or more profiles, then at most one metadata.
            assert tags and tags[0] == 'profile'
            assert tags.count('metadata') <= 1
            assert tags == sorted(tags, key=lambda tag: tag == 'metadata')
            for profile in profiles.findall('profile'):
                _check_profile(profile)


def _check_profile(profile: ET.Element) -> None:
    _attributes(profile, {'ns', 'node'}, {XML_BASE})
    for rules in _children(profile, set(LISTS)):
        item, qualifiers = LISTS[rules.tag]
        _attributes(rules, set(), qualifiers | {XML_BASE})
        assert {rules.attrib[q] for q in qualifiers if q in rules.attrib} <= QUALIFIERS
        assert any(q in rules.attrib for q in qualifiers), f'<{rules.tag}> grants nothing'
        assert len(_children(rules, {item})) >= 1
        for name in rules:
            assert name.text and name.text.strip() == name.text and not len(name), name.text


def _resolved(name: str, ns: str, node: str) -> str:
    """Resolve a policy name as sros2's permissions template does."""
    ns = ns if ns.endswith('/') else ns + '/'
    if name.startswith('/'):
        return name
    if name.startswith('~'):
        return ns + node + name[1:]
    return ns + name


def _granted(kind: str, rule: str) -> set:
    (profile,) = _tree().iter('profile')
    ns, node = profile.get('ns'), profile.get('node')
    return {_resolved(e.text, ns, node) for rules in profile.findall(kind)
            if rules.get(rule) == 'ALLOW' for e in rules}


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    """Start the node; yield its topics and services as rclpy's graph queries see them."""
    domain = domain_id(23)
    # use_sim_time: the /clock subscription a replay needs exists too.
    node = NodeProcess(domain, {'use_sim_time': True, 'origin': [51.47, -0.4543, 25.0]},
                       tmp_path_factory.mktemp('sros2') / 'node.log')
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    peek = Node('policy_check', context=context)
    try:
        def query():
            try:
                found = (peek.get_publisher_names_and_types_by_node('drone_risk', '/'),
                         peek.get_subscriber_names_and_types_by_node('drone_risk', '/'),
                         peek.get_service_names_and_types_by_node('drone_risk', '/'))
            except Exception:  # noqa: B902 - rclpy raises until the node is discovered
                return None
            return found if all(found) else None
        wait_for(query, what='the node in the graph')
        time.sleep(1.0)      # its last endpoints announced
        yield tuple({name for name, _ in names} for names in wait_for(query))
    finally:
        peek.destroy_node()
        rclpy.try_shutdown(context=context)
        assert node.stop() == 0, node.output()


def test_the_policy_grants_exactly_what_the_node_publishes(graph):
    assert _granted('topics', 'publish') == graph[0]


def test_the_policy_grants_exactly_what_the_node_subscribes_to(graph):
    assert _granted('topics', 'subscribe') == graph[1]


def test_the_policy_grants_exactly_the_services_the_node_serves(graph):
    assert _granted('services', 'reply') == graph[2]
    assert not _granted('services', 'request')      # it calls no service
    assert not _granted('actions', 'call') and not _granted('actions', 'execute')


def test_the_policy_is_installed_and_documented():
    assert "_files('config/sros2/*.xml')" in (ROOT / 'setup.py').read_text()
    doc = (ROOT / 'docs' / 'node.md').read_text()
    for word in ('create_keystore', 'create_enclave', 'create_permission',
                 'ROS_SECURITY_KEYSTORE', 'ROS_SECURITY_ENABLE', 'ROS_SECURITY_STRATEGY=Enforce',
                 '--enclave /drone_risk', 'config/sros2/drone_risk_policy.xml'):
        assert word in doc, word
