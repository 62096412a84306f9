#!/usr/bin/env python3
"""Checks the user guide (docs/, an mdBook) after `mdbook build docs`:

1. every relative link and #anchor in the built HTML (target/book) resolves: the file exists
   in the book and, for a fragment, an element with that id is on the page;
2. no mdBook directive was left unexpanded (`{{#include ...}}` of a file that moved);
3. every relative link and #anchor in README.md resolves in the repository (a file, and for a
   link into a Markdown file, a heading with that GitHub-style anchor);
4. every `levelsim` command line in the book's and README.md's ```sh blocks, and every inline
   `levelsim ...` command in their prose, names a real subcommand and only options that
   subcommand defines (the options listed by `levelsim <command> --help`, not any text of it;
   needs --cli), and every `bash FILE` line names a file that exists. Blocks marked
   ```sh,ignore are not checked (the page says why: a tool the project does not install);
5. with --run, every `levelsim` command of the ```sh blocks runs, page by page in a fresh
   folder of its own, in the page's order (a later command reads what an earlier wrote;
   `bash scripts/main` stands for its `levelsim run heightmap`): `run` with its duration cut to
   8 s (`--set duration=8`, or less if the page sets less) and `frontier` with `--duration` cut
   to 7 s; a run that ends with its outcome (exit 1: `route_not_completed`,
   `startup_not_done`, a ladder that did not converge) counts as working, any other failure
   (an option that does not parse, a default that no longer works) is a problem.

The Python blocks are run elsewhere: docs/python.md's example by python/tests/test_readme.py,
every other ```python block by tests/python/test_book_examples.py.

Usage: python3 tests/check_book.py [--book target/book] [--cli target/release/levelsim]
Exit 0 when everything resolves; otherwise one line per problem and exit 1.
"""

import argparse
import html.parser
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


class Page(html.parser.HTMLParser):
    """The ids and the link targets (href, src) of one HTML page."""

    def __init__(self):
        super().__init__()
        self.ids, self.links = set(), []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        for key in ("href", "src"):
            if a.get(key) is not None:
                self.links.append(a[key])


def relative(link: str) -> bool:
    parts = urlsplit(link)
    return not (parts.scheme or parts.netloc or link.startswith(("//", "javascript:", "data:")))


def resolve(page: Path, link: str) -> tuple[Path, str]:
    """The file a relative link on `page` points to, and its fragment."""
    parts = urlsplit(link)
    return ((page.parent / unquote(parts.path)).resolve() if parts.path else page), unquote(parts.fragment)


def check_html(book: Path) -> list[str]:
    problems, pages = [], {}
    for f in sorted(book.rglob("*.html")):
        p = Page()
        text = f.read_text(errors="replace")
        p.feed(text)
        pages[f.resolve()] = p
        if "{{#" in text:
            problems.append(f"{f.relative_to(book)}: an mdBook directive was not expanded")
    # the chapters, not mdBook's own theme pages (404.html, toc.html): every chapter the summary
    # lists is a page of its own
    for f, p in pages.items():
        for link in filter(relative, p.links):
            target, fragment = resolve(f, link)
            where = f"{f.relative_to(book.resolve())}: link {link!r}"
            if not target.exists():
                problems.append(f"{where}: no file {target}")
                continue
            if target.is_dir():
                target = target / "index.html"
            if fragment and target not in pages:
                problems.append(f"{where}: a fragment into a file that is not a page")
            elif fragment and fragment not in pages[target].ids:
                problems.append(f"{where}: no id {fragment!r} on {target.name}")
    return problems


def github_anchors(md: Path) -> set[str]:
    """The anchors GitHub gives a Markdown file's headings (lower case, punctuation dropped,
    spaces to hyphens, repeats numbered)."""
    seen, out, fence = {}, set(), False
    for line in md.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
        m = None if fence else re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def check_markdown_links(md: Path) -> list[str]:
    problems, fence = [], False
    for number, line in enumerate(md.read_text().splitlines(), 1):
        if line.startswith("```"):
            fence = not fence
        if fence:
            continue
        for link in filter(relative, re.findall(r"\]\(([^)\s]+)\)", line)):
            target, fragment = resolve(md, link)
            where = f"{md.relative_to(ROOT)}:{number}: link {link!r}"
            if not target.exists():
                problems.append(f"{where}: no file")
            elif fragment and target.suffix == ".md" and fragment not in github_anchors(target):
                problems.append(f"{where}: no heading with that anchor")
    return problems


def shell_blocks(md: Path):
    """(line number, command) of every command in the page's ```sh blocks; continuation lines
    joined, comments dropped."""
    lang, start, buf = None, 0, []
    for number, line in enumerate(md.read_text().splitlines(), 1):
        if line.startswith("```"):
            if lang is None:
                lang, start = line[3:].strip(), number
            else:
                if lang == "sh":
                    joined = "\n".join(buf).replace("\\\n", " ")
                    for k, cmd in enumerate(joined.splitlines()):
                        cmd = re.sub(r"\s+#.*$", "", cmd).strip()
                        if cmd and not cmd.startswith("#"):
                            yield start + 1 + k, cmd
                lang, buf = None, []
            continue
        if lang is not None:
            buf.append(line)


def inline_commands(md: Path):
    """(line number, command) of every inline `levelsim ...` span in the page's prose (outside
    code blocks); a span with a placeholder subcommand (`levelsim <command>`) is left out."""
    fence = False
    for number, line in enumerate(md.read_text().splitlines(), 1):
        if line.startswith("```"):
            fence = not fence
            continue
        if fence:
            continue
        for span in re.findall(r"`((?:target/release/)?levelsim(?: [^`]*)?)`", line):
            words = span.split()
            if len(words) > 1 and not re.fullmatch(r"-.*|[a-z][a-z0-9-]*", words[1]):
                continue
            yield number, span


def options(help_out: str) -> set[str]:
    """The long options a clap --help lists (its option lines, not its prose)."""
    return set(re.findall(r"^\s+(?:-\w, )?(--[a-z][a-z0-9-]*)", help_out, re.M))


_help_cache: dict[str, str] = {}


def help_text(cli: Path, sub: str | None) -> str | None:
    key = sub or ""
    if key not in _help_cache:
        args = [str(cli)] + ([sub] if sub else []) + ["--help"]
        r = subprocess.run(args, capture_output=True, text=True)
        _help_cache[key] = r.stdout if r.returncode == 0 else None
    return _help_cache[key]


def check_commands(pages: list[Path], cli: Path | None) -> tuple[list[str], int]:
    problems, checked = [], 0
    for md in pages:
        for number, cmd in [*shell_blocks(md), *inline_commands(md)]:
            where = f"{md.relative_to(ROOT)}:{number}: {cmd!r}"
            words = cmd.split()
            if words[0] == "bash" and len(words) > 1:
                checked += 1
                if not (ROOT / words[1]).is_file():
                    problems.append(f"{where}: no file {words[1]}")
                continue
            if Path(words[0]).name != "levelsim" or cli is None:
                continue
            checked += 1
            sub = words[1] if len(words) > 1 and not words[1].startswith("-") else None
            top = help_text(cli, None) or ""
            # a hidden subcommand (fmu-host, sweep-worker, bench) is not listed but answers --help
            if sub and not re.search(rf"^\s+{re.escape(sub)}\s", top, re.M) and help_text(cli, sub) is None:
                problems.append(f"{where}: `levelsim {sub}` is not a subcommand")
                continue
            known = options(help_text(cli, sub) or "")
            for flag in re.findall(r"(?<!\S)(--[a-z][a-z0-9-]*)", cmd):
                if flag != "--help" and flag not in known:
                    problems.append(f"{where}: `levelsim {sub}` has no option {flag}")
    return problems, checked


#: exit-1 outcomes of a shortened run that are not a broken command
OUTCOMES = ("route_not_completed", "startup_not_done", "did not converge", "not converged")


def shortened(words: list[str]) -> list[str]:
    """A block's levelsim command with its run cut short where it takes an override."""
    sub = words[1] if len(words) > 1 else ""
    w = list(words)
    if sub == "run":
        given = [i for i, x in enumerate(w) if x == "--set" and i + 1 < len(w)
                 and w[i + 1].startswith("duration=")]
        if given:
            i = given[0] + 1
            w[i] = f"duration={min(float(w[i].split('=', 1)[1]), 8.0):g}"
        else:
            w += ["--set", "duration=8"]
    if sub == "frontier":
        if "--duration" in w:
            i = w.index("--duration") + 1
            w[i] = f"{min(float(w[i]), 7.0):g}"
        else:
            w += ["--duration", "7"]
    return w


def run_blocks(pages: list[Path], cli: Path) -> tuple[list[str], int]:
    """Run every levelsim command of the pages' sh blocks (see the module's text)."""
    import shlex
    import tempfile
    problems, ran = [], 0
    for md in pages:
        cmds = list(shell_blocks(md))
        if not any(Path(c.split()[0]).name == "levelsim" for _, c in cmds):
            continue
        with tempfile.TemporaryDirectory(prefix="check_book-") as work:
            for number, cmd in cmds:
                words = shlex.split(cmd)
                if words[:2] == ["bash", "scripts/main"]:
                    words = ["levelsim", "run", "heightmap"]
                if Path(words[0]).name != "levelsim":
                    continue
                if any(re.fullmatch(r"[A-Z][A-Z0-9_]*(\.\w+)?|\[.*|.*\]|\.\.\.", x) for x in words[1:]):
                    continue  # a synopsis with placeholders (FILE.fmu [--input in.csv] ...)
                # a file of the repository the block names (examples/real-robot.toml) is
                # given as it is in the checkout: the commands run in a folder of their own
                words = [w if w.startswith("-") or "/" not in w or not (ROOT / w).is_file()
                         else str(ROOT / w) for w in words]
                words = [str(cli)] + shortened(words)[1:]
                ran += 1
                r = subprocess.run(words, cwd=work, capture_output=True, text=True, timeout=600)
                out = r.stdout + r.stderr
                if r.returncode == 0 or (r.returncode == 1 and any(o in out for o in OUTCOMES)):
                    continue
                last = [l for l in out.splitlines() if l.strip()][-1:] or ["(no output)"]
                problems.append(f"{md.relative_to(ROOT)}:{number}: {cmd!r} failed "
                                f"(exit {r.returncode}): {last[0][:300]}")
    return problems, ran


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--book", type=Path, default=ROOT / "target" / "book")
    ap.add_argument("--cli", type=Path, default=None, help="the levelsim binary, for the sh blocks")
    ap.add_argument("--run", action="store_true", help="run the sh blocks' levelsim commands (needs --cli)")
    a = ap.parse_args()
    if not (a.book / "index.html").is_file():
        print(f"check_book: {a.book}/index.html missing: run `mdbook build docs` first")
        return 1
    pages = sorted(DOCS.glob("*.md"))
    problems = check_html(a.book)
    problems += check_markdown_links(ROOT / "README.md")
    cmd_problems, commands = check_commands(pages + [ROOT / "README.md"], a.cli)
    problems += cmd_problems
    ran = 0
    if a.run and a.cli:
        run_problems, ran = run_blocks(pages + [ROOT / "README.md"], a.cli.resolve())
        problems += run_problems
    n_html = len(list(a.book.rglob("*.html")))
    for p in problems:
        print(p)
    print(f"check_book: {n_html} HTML pages, README.md, {commands} commands (blocks and inline) checked"
          f"{'' if a.cli else ' (levelsim lines skipped: no --cli)'}"
          f"{f', {ran} run' if a.run else ''}; {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
