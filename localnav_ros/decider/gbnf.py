"""A GBNF checker that rejects what llama.cpp would crash on, and bounds a grammar's output.

llama-cpp-python hands a grammar to llama.cpp unchecked, and llama.cpp answers a bad one by
crashing the whole process (a graph of nodes, not one request). So every grammar passes
through `check_gbnf` first. The parser follows llama.cpp's grammar-parser (rule names of
letters, digits and '-', newlines ending a rule outside parentheses, the same escapes), and
additionally requires a root rule, defined references, no duplicate rules and no left
recursion. `worst_case_bytes` gives the longest output the grammar allows, so `max_tokens`
can cover it (a token is at least one byte) and output is never cut mid-structure.
"""

from __future__ import annotations

from dataclasses import dataclass

from localnav_ros.decider.errors import DeciderError

__all__ = ["Grammar", "check_gbnf", "worst_case_bytes"]

_ESCAPES = {"n": "\n", "r": "\r", "t": "\t", "\\": "\\", '"': '"', "[": "[", "]": "]"}
_HEX_DIGITS = {"x": 2, "u": 4, "U": 8}


@dataclass(frozen=True)
class _Lit:
    text: str


@dataclass(frozen=True)
class _Class:
    ranges: tuple[tuple[int, int], ...]
    negated: bool


@dataclass(frozen=True)
class _Any:
    pass


@dataclass(frozen=True)
class _Ref:
    name: str


@dataclass(frozen=True)
class _Seq:
    items: tuple[_Node, ...]


@dataclass(frozen=True)
class _Alt:
    options: tuple[_Seq, ...]


@dataclass(frozen=True)
class _Rep:
    item: _Node
    min_count: int
    max_count: int | None  # None: unbounded


_Node = _Lit | _Class | _Any | _Ref | _Seq | _Alt | _Rep


@dataclass(frozen=True)
class Grammar:
    """A checked GBNF grammar: its text and its rules by name."""

    text: str
    rules: dict[str, _Alt]


def _is_word_char(char: str) -> bool:
    return char.isascii() and (char.isalnum() or char == "-")


class _Parser:
    """Recursive descent over the GBNF text; errors name the position and the fix."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0

    def fail(self, what: str) -> DeciderError:
        line = self.text.count("\n", 0, self.pos) + 1
        near = self.text[self.pos : self.pos + 20]
        return DeciderError(f"invalid GBNF grammar at line {line} (near {near!r}): {what}")

    def peek(self) -> str:
        return self.text[self.pos] if self.pos < len(self.text) else ""

    def skip_space(self, newline_ok: bool) -> None:
        while self.pos < len(self.text):
            char = self.text[self.pos]
            if char in " \t" or (newline_ok and char in "\r\n"):
                self.pos += 1
            elif char == "#":
                while self.pos < len(self.text) and self.text[self.pos] not in "\r\n":
                    self.pos += 1
            else:
                return

    def name(self) -> str:
        start = self.pos
        while self.pos < len(self.text) and _is_word_char(self.text[self.pos]):
            self.pos += 1
        if self.pos == start:
            raise self.fail("expected a rule name")
        if self.peek() == "_" or (self.peek().isalnum() and not self.peek().isascii()):
            raise self.fail(
                f"rule name {self.text[start : self.pos + 1]!r}... holds {self.peek()!r}: "
                "rule names may hold only ASCII letters, digits and '-'"
            )
        return self.text[start : self.pos]

    def char(self) -> int:
        if self.pos >= len(self.text):
            raise self.fail("unexpected end of input inside a literal or character class")
        char = self.text[self.pos]
        if char != "\\":
            self.pos += 1
            return ord(char)
        escape = self.text[self.pos + 1 : self.pos + 2]
        if escape in _ESCAPES:
            self.pos += 2
            return ord(_ESCAPES[escape])
        if escape in _HEX_DIGITS:
            digits = self.text[self.pos + 2 : self.pos + 2 + _HEX_DIGITS[escape]]
            if len(digits) != _HEX_DIGITS[escape] or any(
                d not in "0123456789abcdefABCDEF" for d in digits
            ):
                raise self.fail(f"escape \\{escape} needs {_HEX_DIGITS[escape]} hex digits")
            self.pos += 2 + len(digits)
            code = int(digits, 16)
            if code > 0x10FFFF:
                raise self.fail(f"code point {code:#x} is beyond Unicode")
            return code
        raise self.fail(f"unknown escape \\{escape}; use \\n \\r \\t \\\\ \\\" \\[ \\] \\xHH")

    def literal(self) -> _Lit:
        self.pos += 1  # opening quote
        chars = []
        while self.peek() != '"':
            if not self.peek():
                raise self.fail("unterminated string literal: add the closing '\"'")
            chars.append(chr(self.char()))
        self.pos += 1
        return _Lit("".join(chars))

    def char_class(self) -> _Class:
        self.pos += 1  # opening bracket
        negated = self.peek() == "^"
        if negated:
            self.pos += 1
        ranges = []
        while self.peek() != "]":
            if not self.peek():
                raise self.fail("unterminated character class: add the closing ']'")
            low = self.char()
            high = low
            if self.peek() == "-" and self.text[self.pos + 1 : self.pos + 2] not in ("]", ""):
                self.pos += 1
                high = self.char()
                if high < low:
                    raise self.fail(f"character range {chr(low)!r}-{chr(high)!r} is reversed")
            ranges.append((low, high))
        self.pos += 1
        return _Class(tuple(ranges), negated)

    def repetition(self, item: _Node) -> _Rep:
        self.pos += 1  # opening brace
        self.skip_space(False)
        min_count = self.integer()
        max_count: int | None = min_count
        self.skip_space(False)
        if self.peek() == ",":
            self.pos += 1
            self.skip_space(False)
            max_count = self.integer() if self.peek().isdigit() else None
            self.skip_space(False)
        if self.peek() != "}":
            raise self.fail("expected '}' closing a {m,n} repetition")
        self.pos += 1
        if max_count is not None and max_count < min_count:
            raise self.fail(f"repetition {{{min_count},{max_count}}} has max below min")
        return _Rep(item, min_count, max_count)

    def integer(self) -> int:
        start = self.pos
        while self.peek().isascii() and self.peek().isdigit():
            self.pos += 1
        if self.pos == start:
            raise self.fail("expected a number in a {m,n} repetition")
        return int(self.text[start : self.pos])

    def sequence(self, nested: bool) -> _Seq:
        items: list[_Node] = []
        while True:
            char = self.peek()
            if char == '"':
                items.append(self.literal())
            elif char == "[":
                items.append(self.char_class())
            elif char == "(":
                self.pos += 1
                self.skip_space(True)
                group = self.alternatives(nested=True)
                if self.peek() != ")":
                    raise self.fail("expected ')' closing a group")
                self.pos += 1
                items.append(group)
            elif char == ".":
                self.pos += 1
                items.append(_Any())
            elif char in ("*", "+", "?", "{"):
                if not items:
                    raise self.fail(f"{char!r} has no preceding item to repeat")
                if char == "{":
                    items[-1] = self.repetition(items[-1])
                else:
                    self.pos += 1
                    low, high = {"*": (0, None), "+": (1, None), "?": (0, 1)}[char]
                    items[-1] = _Rep(items[-1], low, high)
            elif char and _is_word_char(char):
                items.append(_Ref(self.name()))
            else:
                return _Seq(tuple(items))
            self.skip_space(nested)

    def alternatives(self, nested: bool) -> _Alt:
        options = [self.sequence(nested)]
        while self.peek() == "|":
            self.pos += 1
            self.skip_space(True)
            options.append(self.sequence(nested))
        return _Alt(tuple(options))

    def grammar(self) -> dict[str, _Alt]:
        rules: dict[str, _Alt] = {}
        self.skip_space(True)
        while self.pos < len(self.text):
            name = self.name()
            self.skip_space(False)
            if not self.text.startswith("::=", self.pos):
                raise self.fail(f"expected '::=' after rule name {name!r}")
            self.pos += 3
            self.skip_space(True)
            if name in rules:
                raise self.fail(f"rule {name!r} is defined twice")
            rules[name] = self.alternatives(nested=False)
            if self.peek() not in ("\r", "\n", ""):
                raise self.fail("expected the end of the rule (a newline)")
            self.skip_space(True)
        return rules


def _references(node: _Node) -> list[str]:
    if isinstance(node, _Ref):
        return [node.name]
    if isinstance(node, _Seq):
        return [name for item in node.items for name in _references(item)]
    if isinstance(node, _Alt):
        return [name for option in node.options for name in _references(option)]
    if isinstance(node, _Rep):
        return _references(node.item)
    return []


def _nullable(node: _Node, rules: dict[str, _Alt], nullable_rules: set[str]) -> bool:
    if isinstance(node, _Lit):
        return node.text == ""
    if isinstance(node, (_Class, _Any)):
        return False
    if isinstance(node, _Ref):
        return node.name in nullable_rules
    if isinstance(node, _Seq):
        return all(_nullable(item, rules, nullable_rules) for item in node.items)
    if isinstance(node, _Alt):
        return any(_nullable(option, rules, nullable_rules) for option in node.options)
    return node.min_count == 0 or _nullable(node.item, rules, nullable_rules)


def _left_references(node: _Node, nullable_rules: set[str], rules: dict[str, _Alt]) -> set[str]:
    """Rules that can start `node` (reachable with no input consumed before them)."""
    if isinstance(node, _Ref):
        return {node.name}
    if isinstance(node, _Rep):
        return _left_references(node.item, nullable_rules, rules)
    if isinstance(node, _Alt):
        return set().union(*(_left_references(o, nullable_rules, rules) for o in node.options))
    if isinstance(node, _Seq):
        found: set[str] = set()
        for item in node.items:
            found |= _left_references(item, nullable_rules, rules)
            if not _nullable(item, rules, nullable_rules):
                break
        return found
    return set()


def _check_left_recursion(rules: dict[str, _Alt]) -> None:
    nullable_rules: set[str] = set()
    changed = True
    while changed:
        changed = False
        for name, body in rules.items():
            if name not in nullable_rules and _nullable(body, rules, nullable_rules):
                nullable_rules.add(name)
                changed = True
    starts = {name: _left_references(body, nullable_rules, rules) for name, body in rules.items()}
    for name in rules:
        seen: set[str] = set()
        frontier = set(starts[name])
        while frontier:
            current = frontier.pop()
            if current == name:
                raise DeciderError(
                    f"invalid GBNF grammar: rule {name!r} is left-recursive (llama.cpp rejects "
                    "it); rewrite it with a repetition such as x ::= y ( op y )*"
                )
            if current not in seen:
                seen.add(current)
                frontier |= starts.get(current, set())


def check_gbnf(text: str) -> Grammar:
    """Parse and check a GBNF grammar; raises DeciderError on anything llama.cpp rejects.

    Args:
        text: The grammar source.

    Returns:
        The checked grammar.

    Raises:
        DeciderError: naming the line, the offending text and the fix.
    """
    rules = _Parser(text).grammar()
    if "root" not in rules:
        raise DeciderError("invalid GBNF grammar: no 'root' rule; define root ::= ...")
    for name, body in rules.items():
        for reference in _references(body):
            if reference not in rules:
                raise DeciderError(
                    f"invalid GBNF grammar: rule {name!r} references undefined rule "
                    f"{reference!r}; define it or fix the name"
                )
    _check_left_recursion(rules)
    return Grammar(text=text, rules=rules)


def _utf8_width(code_point: int) -> int:
    return len(chr(code_point).encode("utf-8", errors="surrogatepass"))


def _max_bytes(node: _Node, rules: dict[str, _Alt], stack: tuple[str, ...]) -> int:
    if isinstance(node, _Lit):
        return len(node.text.encode("utf-8", errors="surrogatepass"))
    if isinstance(node, _Any) or (isinstance(node, _Class) and node.negated):
        return 4
    if isinstance(node, _Class):
        return max((_utf8_width(high) for _, high in node.ranges), default=0)
    if isinstance(node, _Ref):
        if node.name in stack:
            raise DeciderError(
                f"grammar is unbounded: rule {node.name!r} is recursive; "
                "use a bounded repetition x{0,n}"
            )
        return _max_bytes(rules[node.name], rules, (*stack, node.name))
    if isinstance(node, _Seq):
        return sum(_max_bytes(item, rules, stack) for item in node.items)
    if isinstance(node, _Alt):
        return max(_max_bytes(option, rules, stack) for option in node.options)
    if node.max_count is None:
        raise DeciderError(
            "grammar is unbounded: it holds '*', '+' or '{m,}'; use a bounded repetition x{0,n}"
        )
    return node.max_count * _max_bytes(node.item, rules, stack)


def worst_case_bytes(grammar: Grammar) -> int:
    """The longest output the grammar allows, in UTF-8 bytes.

    Raises:
        DeciderError: when the grammar allows unbounded output (recursion, '*', '+').
    """
    return _max_bytes(_Ref("root"), grammar.rules, ())
