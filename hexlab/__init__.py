"""hexlab: evolve and explore hexapod walking gaits (Currie, Beckerleg & Collins 2010)."""

__version__ = "0.1.0"
