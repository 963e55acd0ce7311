"""What the paper's text says about when runs reach their outcomes, and the run length at which
outcomes are compared as final: shared by outcomes.py and standing.py (no imports, so that
standing.py reads the reports without h5py or numpy)."""

# Runs whose bands the paper says came only "eventually", with no time given: B ("the initial
# 17 bands are eventually reduced to 11"), C ("this run eventually develops axial
# segregation"), E and J ("the run pairs are E and J that eventually produce 6 and 3 bands"), R
# ("eventually three axial bands") and S ("eventually two weakly developed axial bands appear
# (the outcome of this long run is less clear than usual since a final state had yet to
# develop)"). A settled count, none included, is compared with theirs only at LONG_ENOUGH of the
# paper's run length: R held 5 bands for 330 revolutions before they merged into its 3.
LATE_BANDS = frozenset({"B", "C", "E", "J", "R", "S"})
LATE_BANDS_TEXT = ", ".join(sorted(LATE_BANDS))  # for the report
LONG_ENOUGH = 0.9  # fraction of the paper's revolutions at which outcomes are compared as final
LONG_ENOUGH_PCT = round(100 * LONG_ENOUGH)  # for the report
