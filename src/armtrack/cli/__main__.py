from armtrack.cli import console

console()
