"""Property-based fuzzing (Hypothesis) of the three parsers a user feeds: the bag reader, the
engine / scenario config loaders and the CSV importer.  The shared machinery is in
:mod:`fuzz.support`; ``make test`` runs 100 examples of each property, ``make test-long``
1,000 (the ``long`` marker)."""
