"""Id lists in diagnostic values: any id, commas and percent signs too, reads back exactly."""

from drone_risk_ros.tracking.id_lists import escape_id
from drone_risk_ros.tracking.id_lists import id_list
from drone_risk_ros.tracking.id_lists import split_ids
from drone_risk_ros.tracking.id_lists import split_stamped
from drone_risk_ros.tracking.id_lists import stamped_list
from drone_risk_ros.tracking.stamps import stamp_text
from hypothesis import given
from hypothesis import settings
from hypothesis import strategies as st

IDS = st.lists(st.text(st.characters(blacklist_characters='\ufffd'), min_size=1), max_size=6)


@settings(derandomize=True, max_examples=300)
@given(IDS)
def test_a_list_of_ids_reads_back_exactly(ids):
    assert split_ids(id_list(ids)) == ids


@settings(derandomize=True, max_examples=300)
@given(IDS, st.integers(0, 2**62))
def test_a_list_of_stamped_ids_reads_back_exactly(ids, ns):
    pairs = [(i, ns + k) for k, i in enumerate(ids)]
    assert split_stamped(stamped_list(pairs)) == [(i, stamp_text(s)) for i, s in pairs]


def test_plain_ids_read_as_themselves_and_the_tricky_ones_are_escaped():
    assert id_list(['drone_a', 'rid 7', 'DEP1']) == 'drone_a,rid 7,DEP1'
    assert escape_id('a,b') == 'a%2Cb' and escape_id('50%') == '50%25'
    assert split_ids('%252C') == ['%2C'] and split_ids('') == []
    assert split_ids(id_list(['', 'x'])) == ['', 'x']
