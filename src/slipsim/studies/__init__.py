"""The thesis's two studies, end to end: ``slipsim study steady`` (chapter 8) and
``slipsim study onset`` (chapter 9).  Each runs its preset, analyses it with
:mod:`slipsim.analysis`, repeats short runs with the parameters the thesis does not give
changed, and writes a table of slipsim's numbers beside the thesis's."""
