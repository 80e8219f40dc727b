"""The command-line tools beside `run`: bench, fit, the thesis comparison (`validate`) and the
notebook's back end."""
