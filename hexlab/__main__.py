from hexlab.cli import run

run()
