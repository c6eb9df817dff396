"""The GBNF checker catches what would crash llama.cpp, before llama.cpp sees it."""

import pytest

from localnav_ros.decider import DeciderError, check_gbnf, worst_case_bytes


def test_a_well_formed_grammar_passes_with_its_rules():
    grammar = check_gbnf('root ::= "a" item{0,3}\nitem ::= [a-z] | "-"  # comment\n')
    assert set(grammar.rules) == {"root", "item"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('root ::= object_id\nobject_id ::= "1"\n', "may hold only ASCII letters"),
        ('root ::= item\n', "undefined rule 'item'"),
        ('start ::= "a"\n', "no 'root' rule"),
        ('root ::= "abc\n', "unterminated string literal"),
        ("root ::= [a-z\n", "unterminated character class"),
        ('root ::= ("a" | "b"\n', "expected '\\)'"),
        ('root ::= "a" "b")\n', "end of the rule"),
        ("root ::= *\n", "no preceding item"),
        ('root ::= "a"{2,1}\n', "max below min"),
        ('root ::= "a"{2\n', "expected '}'"),
        ('root ::= "\\q"\n', "unknown escape"),
        ('root ::= "\\x4"\n', "needs 2 hex digits"),
        ("root ::= [z-a]\n", "reversed"),
        ('root ::= "a"\nroot ::= "b"\n', "defined twice"),
        ('root ::= "a"\n| "b"\n', "expected a rule name"),
        ('root "a"\n', "expected '::='"),
        ('root ::= expr\nexpr ::= expr "+" "1" | "1"\n', "left-recursive"),
        ('root ::= a\na ::= b? a "x"\nb ::= "y"\n', "left-recursive"),
    ],
)
def test_a_bad_grammar_is_rejected_with_the_reason(text, message):
    with pytest.raises(DeciderError, match=message):
        check_gbnf(text)


def test_right_recursion_is_legal_but_unbounded():
    grammar = check_gbnf('root ::= "a" root | "b"\n')
    with pytest.raises(DeciderError, match="recursive"):
        worst_case_bytes(grammar)


def test_a_star_makes_the_grammar_unbounded():
    with pytest.raises(DeciderError, match="unbounded"):
        worst_case_bytes(check_gbnf('root ::= "a"*\n'))


def test_worst_case_counts_the_longest_alternative_and_repetitions():
    grammar = check_gbnf('root ::= "<" body ">"\nbody ::= "xy" | [a-z]{0,5} | "\\u00e9"\n')
    assert worst_case_bytes(grammar) == 2 + 5


def test_worst_case_counts_non_ascii_classes_as_four_bytes():
    assert worst_case_bytes(check_gbnf("root ::= [^<]{0,3}\n")) == 12
    assert worst_case_bytes(check_gbnf('root ::= "\\u00e9"\n')) == 2
