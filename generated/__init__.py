"""Generated models, one package per boom count (never edited by hand: see derive/)."""
