"""Replace the table between a Markdown file's `<!-- NAME -->` and `<!-- /NAME -->` markers
with a stamp line and a table: a rerun of a benchmark script replaces its table.

Usage: replace-table.py FILE NAME STAMP TABLE
"""
import sys


def main():
    path, name, stamp, table = sys.argv[1:]
    text = open(path).read()
    begin, end = f"<!-- {name} -->", f"<!-- /{name} -->"
    if begin not in text or end not in text:
        sys.exit(f"{path}: no {begin} … {end} markers")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(path, "w") as f:
        f.write(f"{head}{begin}\n{stamp}\n\n{table}\n{end}{tail}")
    print(f"table written to {path}")


if __name__ == "__main__":
    main()
