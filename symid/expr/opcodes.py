"""Opcodes shared by the expression evaluator and the SNGP engine.

Terminals come first: ``VAR`` (operand: the variable's column) and ``CONST``
(operand: the index into the constant table).  Function opcodes start at
``FIRST_FUNCTION``; unary functions have ``opcode >= FIRST_UNARY``.
"""

VAR = 0
CONST = 1
ADD = 2
SUB = 3
MUL = 4
DIV = 5
SQUARE = 6
CUBE = 7
SIN = 8
COS = 9
TAN = 10
SIGN = 11
EXP = 12
LOG = 13
SQRT = 14
TANH = 15

FIRST_FUNCTION = ADD
FIRST_UNARY = SQUARE
N_OPCODES = 16


def arity(opcode: int) -> int:
    """Number of operands of an opcode (0 for terminals)."""
    if opcode < FIRST_FUNCTION:
        return 0
    return 2 if opcode < FIRST_UNARY else 1
