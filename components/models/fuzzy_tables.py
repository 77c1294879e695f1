"""Fuzzy rule tables 4.1-4.3 of the paper (fuzzy gain scheduling of the PID).

Each table is 7 x 7: rows are the heading error e, columns its rate ec, both in the
order of :data:`LABELS` (NB NM NS ZE PS PM PB). ``TABLE[i][j]`` is the output set of the
rule "if e is LABELS[i] and ec is LABELS[j] then dK is TABLE[i][j]" (eq. 47).

Transcription note: table 4.2 (dKi), row PS, column NS reads "PD" in the paper, which is
not a set name. It is read as "PS": the table is symmetric about row ZE (row NS, column
NS is PS) and "D"/"S" is a plausible OCR/typing slip.
"""

LABELS = ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")

# Table 4.1: fuzzy control rules of dKp (rows e NB..PB, columns ec NB..PB)
DKP_TABLE = (
    ("PB", "PM", "PM", "PB", "PB", "PB", "PM"),  # e = NB
    ("PB", "PM", "PM", "PB", "PM", "PS", "ZE"),  # e = NM
    ("PM", "PS", "ZE", "PS", "ZE", "NS", "NM"),  # e = NS
    ("ZE", "ZE", "ZE", "ZE", "ZE", "ZE", "ZE"),  # e = ZE
    ("NM", "NS", "ZE", "PS", "ZE", "PS", "PM"),  # e = PS
    ("ZE", "PS", "PM", "PB", "PM", "PM", "PB"),  # e = PM
    ("PM", "PB", "PB", "PB", "PM", "PM", "PB"),  # e = PB
)

# Table 4.2: fuzzy control rules of dKi ("PD" at row PS, column NS read as PS)
DKI_TABLE = (
    ("ZE", "ZE", "ZE", "ZE", "ZE", "ZE", "ZE"),  # e = NB
    ("ZE", "ZE", "ZE", "ZE", "ZE", "ZE", "ZE"),  # e = NM
    ("ZE", "ZE", "PS", "PM", "PS", "ZE", "ZE"),  # e = NS
    ("ZE", "PS", "PM", "PB", "PM", "PS", "ZE"),  # e = ZE
    ("ZE", "ZE", "PS", "PM", "PS", "ZE", "ZE"),  # e = PS  (paper: "PD" at ec = NS)
    ("ZE", "ZE", "ZE", "ZE", "ZE", "ZE", "ZE"),  # e = PM
    ("ZE", "ZE", "ZE", "ZE", "ZE", "ZE", "ZE"),  # e = PB
)

# Table 4.3: fuzzy control rules of dKd
DKD_TABLE = (
    ("PB", "PM", "PS", "NB", "NM", "NS", "ZE"),  # e = NB
    ("PB", "PM", "PS", "NM", "NS", "ZE", "ZE"),  # e = NM
    ("PB", "PM", "PS", "ZE", "PS", "PM", "PB"),  # e = NS
    ("PM", "PS", "ZE", "ZE", "ZE", "PS", "PM"),  # e = ZE
    ("PB", "PM", "PS", "ZE", "PS", "PM", "PB"),  # e = PS
    ("ZE", "ZE", "NS", "NM", "PS", "PM", "PB"),  # e = PM
    ("ZE", "NS", "NM", "NB", "PS", "PM", "PB"),  # e = PB
)

# output name -> table, in the order the scheduler returns them
TABLES = {"dKp": DKP_TABLE, "dKi": DKI_TABLE, "dKd": DKD_TABLE}


def table_indices(table):
    """The table as a 7 x 7 nested tuple of set indices (0 = NB ... 6 = PB)."""
    return tuple(tuple(LABELS.index(cell) for cell in row) for row in table)
