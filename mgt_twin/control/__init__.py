"""Controllers of the MICRO-10: the IRB speed loop and the TOT fuel loop."""
