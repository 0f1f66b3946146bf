"""The examples: the paper's flaps, the hand (made by make_hand.py), a first
MOP program, the paper's Figure 2 and its minute of film.

They install as `mop.examples` (setup.py maps this folder there, as it maps
runtime/ to `mop.runtime`), so that `mopc new` finds them in a wheel as well
as in a checkout. These files are the only copies: the tests, the tutorial
and `mopc new` all read them from here."""

# What `mopc new DIR` puts in a new folder, in this order: the bodies, then
# the programs that load them. The MOTION program of the flaps is left out
# because the tutorial has the reader write it.
STARTER = ("flaps.body", "hand.body", "first.mop", "figure2.mop", "hand-minute.mop")
