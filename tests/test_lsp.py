"""`revsub lsp` (revsub/lsp.py) driven over stdio by a real LSP client (pytest-lsp): initialize,
diagnostics on open and as the user types (exact ranges), hover, completion, definition,
references, rename, symbols, formatting, bad input, shutdown."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import pytest_lsp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lsprotocol import types as T
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities
from test_fuzz import mutated, programs

from revsub.build import load
from revsub.fmt import format_text
from revsub.lang.source import Source
from revsub.lsp import analyse, completions, hover_text, rename_problem

ROOT = Path(__file__).resolve().parents[1]
VASE = (ROOT / "examples" / "vase.rsub").read_text()


# one server for the module (each test opens its own documents): as in an editor session
aio = pytest.mark.asyncio(loop_scope="module")


@pytest_lsp.fixture(
    config=ClientServerConfig(server_command=[sys.executable, "-m", "revsub", "lsp"],
                              server_env=dict(os.environ, PYTHONPATH=str(ROOT))),
    scope="module",
)
async def client(lsp_client: LanguageClient):
    # the capabilities VS Code sends (the extension's client)
    lsp_client.initialized_with = await lsp_client.initialize_session(
        T.InitializeParams(capabilities=client_capabilities("visual-studio-code")))
    yield
    await lsp_client.shutdown_session()


def _uri(tmp_path, name="m.rsub", saved=True):
    """A document's URI: a file on disk (``saved``) or a new one not saved yet."""
    if saved:
        (tmp_path / name).write_text(VASE)
    return (tmp_path / name).as_uri()


async def _open(client, uri, text, version=1):
    client.text_document_did_open(T.DidOpenTextDocumentParams(
        T.TextDocumentItem(uri=uri, language_id="rsub", version=version, text=text)))
    return await _diagnostics(client, uri, version)


async def _change(client, uri, text, version):
    client.text_document_did_change(T.DidChangeTextDocumentParams(
        T.VersionedTextDocumentIdentifier(uri=uri, version=version),
        [T.TextDocumentContentChangeWholeDocument(text=text)]))
    return await _diagnostics(client, uri, version)


async def _diagnostics(client, uri, version):
    while True:
        params = await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        if params.uri == uri and params.version == version:
            return list(params.diagnostics)


def _range(d):
    r = d.range
    return (r.start.line, r.start.character, r.end.line, r.end.character)


def _pos(text, needle, offset=0, nth=0):
    """The LSP position of the nth occurrence of ``needle`` in ``text`` (plus offset)."""
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    i += offset
    line = text.count("\n", 0, i)
    return T.Position(line, i - (text.rfind("\n", 0, i) + 1))


@aio
async def test_capabilities(client):
    result = client.initialized_with
    caps = result.capabilities
    assert result.server_info.name == "revsub"
    assert caps.text_document_sync.change == T.TextDocumentSyncKind.Full
    assert caps.hover_provider and caps.definition_provider and caps.references_provider
    assert caps.rename_provider.prepare_provider
    assert caps.document_symbol_provider and caps.document_formatting_provider
    assert " " in caps.completion_provider.trigger_characters


@aio
async def test_diagnostics_on_open_and_as_the_user_types(client, tmp_path):
    uri = _uri(tmp_path)
    assert await _open(client, uri, VASE) == []

    # a semantic error: the exact range of the unknown name
    bad = VASE.replace("(0.6*r, 0.7*h)", "(0.6*rr, 0.7*h)")
    diags = await _change(client, uri, bad, 2)
    assert [d.message for d in diags] == ["unknown name 'rr' (did you mean 'r'?)"]
    p = _pos(bad, "0.6*rr", 4)
    assert _range(diags[0]) == (p.line, p.character, p.line, p.character + 2)
    assert diags[0].severity == T.DiagnosticSeverity.Error and diags[0].source == "revsub"

    # a syntax error while typing, located where revsub check locates it
    typing = VASE.replace("segments 12", "segments 12 +")
    diags = await _change(client, uri, typing, 3)
    assert len(diags) == 1 and "expected" in diags[0].message
    assert [(d.message, _range(d)) for d in diags] == load_errors(typing)
    p = _pos(typing, "4\n", nth=0)
    assert _range(diags[0]) == (p.line, p.character, p.line, p.character + 1)

    # every diagnostic of the model's checks, in source order, each at its place
    two = VASE.replace("segments 12", "segments 3").replace("(foot, 0) sharp", "(foot, 0) sharp "
                                                            "tension 0")
    diags = await _change(client, uri, two, 4)
    expected = load_errors(two)
    assert [(d.message, _range(d)) for d in diags] == expected

    assert await _change(client, uri, VASE, 5) == []


def load_errors(text):
    """`revsub check`'s diagnostics of a text as (message, LSP range) (a position past the end
    of its line is at the line's end, as LSP reads it)."""
    from revsub.lang.source import RsubError

    lines = text.split("\n")

    def at(line, column):
        if line > len(lines):
            return len(lines) - 1, len(lines[-1])
        return line - 1, min(column - 1, len(lines[line - 1]))

    try:
        load(Source.from_bytes(text.encode("utf-8", "surrogatepass"), "m.rsub"))
    except RsubError as exc:
        return [(d.message, (*at(d.span.line, d.span.column), *at(d.span.end_line,
                                                                    d.span.end_column))
                 if d.span else (0, 0, 0, 0)) for d in exc.diagnostics]
    return []


@aio
async def test_ranges_are_in_utf16_units(client, tmp_path):
    uri = _uri(tmp_path)
    # '𝑥' is outside the BMP: one character for revsub, two UTF-16 units for the client
    diags = await _open(client, uri, 'export s "𝑥.stl" zz\n')
    assert len(diags) == 1 and "found 'zz'" in diags[0].message
    assert _range(diags[0]) == (0, 18, 0, 20)
    h = await client.text_document_hover_async(T.HoverParams(
        T.TextDocumentIdentifier(uri), T.Position(0, 19)))
    assert h is None  # a syntax error: no names known
    text = 'let a = 1 # 𝑥𝑥\nlet é = a\nlet b = a + zz # 𝑥\n'
    diags = await _change(client, uri, 'let a = 1\nlet b = "𝑥" + a\n', 2)
    assert _range(diags[0])[:2] == (1, 8)
    del text


@aio
async def test_hover(client, tmp_path):
    uri = _uri(tmp_path)
    await _open(client, uri, VASE)

    async def hover(needle, offset=0, nth=0):
        h = await client.text_document_hover_async(T.HoverParams(
            T.TextDocumentIdentifier(uri), _pos(VASE, needle, offset, nth)))
        return h and h.contents.value

    text = await hover("h = 2.5", 0)
    assert "param h = 2.5 * r" in text and "= 50" in text and "-D h=VALUE" in text
    assert "let" in await hover("foot =") and "= 16" in await hover("foot =")
    shape = load(Source("vase.rsub", VASE)).shapes["vase"]
    v, t = shape.size
    text = await hover("vase = revolve")
    assert f"{v:,} vertices, {t:,} triangles" in text
    assert "x, y in [-26, 26], z in [0, 50]" in text
    assert "axis profile" in await hover("body segments")
    assert "degrees" not in (await hover("units") or "")
    assert await hover("# vase.rsub", 3) is None


@aio
async def test_completion(client, tmp_path):
    uri = _uri(tmp_path)
    await _open(client, uri, VASE)

    async def labels(text, version):
        await _change(client, uri, text, version)
        lines = text.split("\n")
        got = await client.text_document_completion_async(T.CompletionParams(
            T.TextDocumentIdentifier(uri), T.Position(len(lines) - 1, len(lines[-1]))))
        return [i.label for i in got.items]

    assert await labels(VASE + "export ", 2) == ["vase"]
    assert await labels(VASE + "solid x = revolve ", 3) == ["body"]
    after = await labels(VASE + "solid x = revolve body ", 31)
    assert after[:8] == ["angle", "ends", "levels", "limit", "poles", "segments", "shell",
                         "tolerance"]
    assert "solid" in after and "sharp" not in after
    assert await labels(VASE + "solid x = revolve body poles ", 4) == ["pi", "interpolate"]
    expr = await labels(VASE + "let q = 1 + ", 5)
    assert expr[:4] == ["pi", "r", "h", "foot"] and "sqrt" in expr and "solid" not in expr
    assert await labels(VASE + "profile p {\n  (1, 2) ", 7) == [
        "arc", "circle", "default", "round", "sharp", "svg", "tension", "through"]
    assert await labels(VASE + "units ", 8) == ["mm", "cm", "m", "in"]
    assert await labels(VASE + "let q = 1 # a comment ", 9) == []
    # names declared further down are not in scope
    early = "param a = 1\nlet b = a\nparam c = 2\n"
    await _change(client, uri, early, 10)
    got = await client.text_document_completion_async(T.CompletionParams(
        T.TextDocumentIdentifier(uri), T.Position(1, 8)))
    names = [i.label for i in got.items if i.kind == T.CompletionItemKind.Variable]
    assert names == ["a"]


@aio
async def test_definition_references_rename(client, tmp_path):
    uri = _uri(tmp_path)
    await _open(client, uri, VASE)
    doc = T.TextDocumentIdentifier(uri)
    use = _pos(VASE, "r, h) sharp")
    decl = _pos(VASE, "r = 20")

    got = await client.text_document_definition_async(T.DefinitionParams(doc, use))
    assert [(loc.range.start.line, loc.range.start.character) for loc in got] == \
        [(decl.line, decl.character)]

    refs = await client.text_document_references_async(T.ReferenceParams(
        text_document=doc, position=use, context=T.ReferenceContext(include_declaration=True)))
    assert len(refs) == 1 + VASE.count("*r") + VASE.count("(r,") + VASE.count("* r")
    refs_no_decl = await client.text_document_references_async(T.ReferenceParams(
        text_document=doc, position=use, context=T.ReferenceContext(include_declaration=False)))
    assert len(refs_no_decl) == len(refs) - 1

    prep = await client.text_document_prepare_rename_async(T.PrepareRenameParams(doc, use))
    assert prep.placeholder == "r"
    kw = await client.text_document_prepare_rename_async(T.PrepareRenameParams(
        doc, _pos(VASE, "revolve", 2)))
    assert kw is None

    edit = await client.text_document_rename_async(
        T.RenameParams(text_document=doc, position=use, new_name="radius_"))
    changes = edit.changes[uri]
    assert len(changes) == len(refs)
    renamed = _apply(VASE, changes)
    assert "param radius_ = 20" in renamed and "(radius_, h) sharp" in renamed
    assert load(Source("v", renamed)).shapes["vase"].size == \
        load(Source("v", VASE)).shapes["vase"].size

    for bad in ("sin", "segments", "2x", "h"):
        with pytest.raises(Exception, match=r"reserved|not a name|already defined"):
            await client.text_document_rename_async(
                T.RenameParams(text_document=doc, position=use, new_name=bad))

    # a profile and a shape are names of their own spaces
    edit = await client.text_document_rename_async(T.RenameParams(
        text_document=doc, position=_pos(VASE, "vase", 0, 2), new_name="pot"))
    renamed = _apply(VASE, edit.changes[uri])
    assert "solid pot = revolve" in renamed and 'export pot "vase.stl"' in renamed
    assert "# vase.rsub" in renamed


def _apply(text, edits):
    lines = text.split("\n")
    for e in sorted(edits, key=lambda e: (e.range.start.line, e.range.start.character),
                    reverse=True):
        assert e.range.start.line == e.range.end.line
        ln = lines[e.range.start.line]
        lines[e.range.start.line] = (ln[:e.range.start.character] + e.new_text
                                     + ln[e.range.end.character:])
    return "\n".join(lines)


@aio
async def test_symbols_and_formatting(client, tmp_path):
    uri = _uri(tmp_path)
    await _open(client, uri, VASE)
    doc = T.TextDocumentIdentifier(uri)
    syms = await client.text_document_document_symbol_async(T.DocumentSymbolParams(doc))
    assert [(s.name, s.kind) for s in syms] == [
        ("r", T.SymbolKind.Variable), ("h", T.SymbolKind.Variable),
        ("foot", T.SymbolKind.Constant), ("body", T.SymbolKind.Struct),
        ("vase", T.SymbolKind.Class), ("vase → vase.stl", T.SymbolKind.File),
        ("vase → vase.step", T.SymbolKind.File)]
    body = syms[3]
    assert body.range.start.line == _pos(VASE, "profile body").line
    assert body.range.end.line == _pos(VASE, "}").line

    edits = await client.text_document_formatting_async(T.DocumentFormattingParams(
        doc, T.FormattingOptions(tab_size=4, insert_spaces=True)))
    assert len(edits) == 1 and edits[0].new_text == format_text(VASE)
    assert edits[0].range.start == T.Position(0, 0)
    await _change(client, uri, format_text(VASE), 2)
    assert list(await client.text_document_formatting_async(T.DocumentFormattingParams(
        doc, T.FormattingOptions(tab_size=4, insert_spaces=True)))) == []
    await _change(client, uri, "param x = (", 3)
    assert not await client.text_document_formatting_async(T.DocumentFormattingParams(
        doc, T.FormattingOptions(tab_size=4, insert_spaces=True)))


@aio
async def test_bad_input_never_stops_the_server(client, tmp_path):
    uri = _uri(tmp_path)
    await _open(client, uri, VASE)
    cases = [
        "profile p { ((((( ",  # unbalanced
        "let x = " + "(" * 300 + "1" + ")" * 300,  # past the nesting limit
        "param x = 1\n" * 100_000,  # a 100,000-line paste: duplicates, bounded
        "let a = 1\x00",
        "let a = 1\rlet b = 2",
        "let a = \ud800",  # not valid UTF-8 once encoded
        "x" * (3 * 1024 * 1024),  # over the file-size limit
        "",
    ]
    for i, text in enumerate(cases, start=2):
        diags = await _change(client, uri, text, i)
        if text:
            assert diags, text[:20]
            assert all(d.range.start.line >= 0 for d in diags)
    # still serving
    assert await _change(client, uri, VASE, 99) == []
    h = await client.text_document_hover_async(T.HoverParams(
        T.TextDocumentIdentifier(uri), _pos(VASE, "vase = revolve")))
    assert "triangles" in h.contents.value


@aio
async def test_a_document_outside_any_folder(client, tmp_path):
    uri = "untitled:Untitled-1"
    diags = await _open(client, uri, "let a = b\n")
    assert [d.message for d in diags] == ["unknown name 'b'"]
    # a new file not saved yet: its exports are checked against the folder it will be in
    uri = _uri(tmp_path, "new.rsub", saved=False)
    assert await _open(client, uri, VASE) == []
    diags = await _change(client, uri, VASE.replace('"vase.stl"', '"../vase.stl"'), 2)
    assert [d.message for d in diags] == [
        "'../vase.stl' leaves the model's folder: a model writes only inside its own folder"]


@pytest_lsp.fixture(
    config=ClientServerConfig(server_command=[sys.executable, "-m", "revsub", "lsp"],
                              server_env=dict(os.environ, PYTHONPATH=str(ROOT))),
    scope="module",
)
async def nvim(lsp_client: LanguageClient):
    # Neovim offers UTF-8 positions first: the server then speaks UTF-8 byte offsets
    lsp_client.initialized_with = await lsp_client.initialize_session(
        T.InitializeParams(capabilities=client_capabilities("neovim")))
    yield
    await lsp_client.shutdown_session()


@aio
async def test_ranges_in_utf8_units_for_neovim(nvim, tmp_path):
    assert nvim.initialized_with.capabilities.position_encoding == "utf-8"
    uri = _uri(tmp_path)
    # 'é' is two bytes, '𝑥' four: zz starts at character 18, byte 22
    diags = await _open(nvim, uri, 'export s "é𝑥.stl" zz\n')
    assert _range(diags[0]) == (0, 22, 0, 24)
    text = "let é_not_a_name = 1\n"
    diags = await _change(nvim, uri, "param r = 1 # é𝑥\nlet a = r\n", 2)
    assert diags == []
    got = await nvim.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri), position=T.Position(1, 8)))
    assert [(g.range.start.line, g.range.start.character) for g in got] == [(0, 6)]
    del text


@aio
async def test_the_configuration_notification_of_vs_code_is_harmless(client, tmp_path):
    # the extension's client synchronises the `revsub` settings section
    client.workspace_did_change_configuration(T.DidChangeConfigurationParams(
        settings={"revsub": {"server": {"path": "revsub"}, "trace": {"server": "off"}}}))
    uri = _uri(tmp_path)
    assert await _open(client, uri, VASE) == []


@aio
async def test_check_s_diagnostics_on_every_repository_file(client):
    """The server's diagnostics are `revsub check`'s (before meshes): every example and error
    case, replayed as edits of one document."""
    uri = "untitled:replay"
    files = sorted((ROOT / "examples").glob("*.rsub")) + sorted(
        (ROOT / "tests" / "errors").glob("*.rsub"))
    await _open(client, uri, "")
    for version, path in enumerate(files, start=2):
        try:
            text = Source.from_file(str(path)).text
        except Exception:
            continue  # not text (invalid UTF-8): covered by the bad-input test
        diags = await _change(client, uri, text, version)
        got = [(d.message, _range(d)) for d in diags]
        want = load_errors(text)
        if len(want) == 100:  # the server adds the "... more" line of the CLI
            got = got[:100]
        assert got == want, path.name


def test_the_server_imports_neither_ocp_nor_a_mesh_library():
    code = (
        "import sys\n"
        "from revsub.lsp import analyse, hover_text, completions, make_server\n"
        "make_server()\n"
        f"t = open({str(ROOT / 'examples' / 'goblet.rsub')!r}).read()\n"
        "an = analyse(t)\n"
        "assert an.model is not None and not an.diagnostics\n"
        "line = t.split(chr(10)).index('solid goblet = revolve goblet segments 8 levels 4')\n"
        "print(hover_text(an, line + 1, 8)[0].split(chr(10))[2])\n"
        "bad = [m for m in ('OCP', 'build123d', 'cadquery', 'manifold3d', 'matplotlib')"
        " if m in sys.modules]\n"
        "print(bad)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == "[]"
    assert "vertices" in r.stdout


def test_help_does_not_import_pygls_and_a_missing_pygls_is_a_clear_error():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    code = ("import sys, contextlib, io\nfrom revsub.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(['--help'])\n    except SystemExit:\n        pass\n"
            "print([m for m in ('pygls', 'lsprotocol', 'lark') if m in sys.modules])\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.stdout.strip() == "[]", r.stderr
    code = ("import sys\nsys.modules['pygls'] = None\nfrom revsub.cli import main\n"
            "sys.exit(main(['lsp']))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 2
    assert r.stderr.strip() == "revsub: error: revsub lsp needs pygls: pip install 'revsub[lsp]'"


# -- the analysis in-process, on the property corpus --------------------------------------------

@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(programs, mutated().map(lambda b: b.decode("utf-8", "surrogateescape"))),
       st.data())
def test_any_text_gets_answers_and_never_an_exception(text, data):
    """Whatever the text (generated, mutated, invalid), the analysis gives located diagnostics,
    and hover, completion and rename answer at any position without raising."""
    an = analyse(text)
    lines = text.split("\n")
    for d in an.diagnostics:
        assert d.message and "internal error" not in d.message, d.message
        if d.span is not None:
            assert 1 <= d.span.line <= len(lines) + 1
    for _ in range(5):
        line = data.draw(st.integers(1, len(lines)))
        column = data.draw(st.integers(1, len(lines[line - 1]) + 1))
        hover_text(an, line, column)
        for label, kind, _detail in completions(an, text, line, column):
            assert label and kind
        occ = an.at(line, column)
        if occ is not None:
            assert all(o.name == occ.name for o in an.same(occ))
            assert rename_problem(an, occ, "sin") is not None


def test_hover_shows_a_param_s_range_and_description_when_the_ast_has_them():
    """Another branch adds ``range``, ``step`` and ``description`` to ast.Param; the hover reads
    them when they are there (here a subclass stands in for that Param)."""
    from revsub.lang import ast
    from revsub.lang.records import record

    @record
    class RangedParam(ast.Param):
        range: tuple = None
        step: object = None
        description: str | None = None

    text = "param r = 20\nlet a = r\n"
    an = analyse(text)
    st = an.program.statements[0]
    lo, hi = ast.Number(10.0, "10", st.expr.span), ast.Number(30.0, "30", st.expr.span)
    ranged = RangedParam(st.name, st.name_span, st.expr, True, st.span, range=(lo, hi),
                         step=ast.Number(2.0, "2", st.expr.span), description="the radius")
    an.program = ast.Program((ranged, *an.program.statements[1:]))
    an._occurrences = None
    shown, _ = hover_text(an, 2, 9)
    assert "= 20" in shown and "the radius" in shown
    assert "range 20 to 20 step 20" in shown  # the text at the (borrowed) spans


REPLAY = {"version": 1000}


@aio
# the slowest property run of the suite (about 70 ms a case): 2,000 cases in CI, 300 locally
@settings(max_examples=2000 if os.environ.get("CI") else 300, deadline=None,
          suppress_health_check=list(HealthCheck))
@given(text=st.one_of(programs, mutated().map(lambda b: b.decode("utf-8", "surrogateescape"))))
async def test_the_property_corpus_through_the_server(client, text):
    """test_fuzz.py's generated and mutated programs (2,000 in CI, as many as test_fuzz.py
    runs), as edits of one document: the server answers each with check's diagnostics, ranges
    included, and stays up."""
    REPLAY["version"] += 1
    version = REPLAY["version"]
    uri = "untitled:corpus"
    if version == 1001:
        await _open(client, uri, "", version)
    else:
        diags = await _change(client, uri, text, version)
        assert [(d.message, _range(d)) for d in diags][:100] == load_errors(text)


def test_completion_deep_in_a_long_profile_reads_only_its_end():
    an = analyse("param a = 1\n")
    n = 20_000
    text = "profile p {\n" + "    (1, 2)\n" * n + "    (1, 2) "
    labels = [c[0] for c in completions(an, text, n + 2, 12)]
    assert labels == ["arc", "circle", "default", "round", "sharp", "svg", "tension", "through"]
    text = "param a = 1\nprofile p {\n" + "    (1, 2)\n" * n + "    (1, a + "
    labels = [c[0] for c in completions(an, text, n + 3, 14)]
    assert labels[:2] == ["pi", "a"] and "sqrt" in labels


def test_shapes_named_in_shape_expressions_and_export_groups_are_references():
    """Version 2: a shape used in a shape expression or an export group is a use of it (go to
    definition, references and rename find it); a composite defines its name."""
    from revsub.lsp import analyse

    text = ('profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p\n'
            'solid b = a + a move (1, 0, 0)\nexport (a, b) "x.3mf"\n')
    an = analyse(text)
    occ = an.at(2, 7)
    uses = sorted((o.span.line, o.span.column) for o in an.same(occ))
    assert uses == [(2, 7), (3, 11), (3, 15), (4, 9)]
    b = an.at(4, 12)
    assert an.declaration(b.space, b.name).span.line == 3


def test_hover_over_a_shape_expression_tells_its_parts():
    """A solid made by an expression has no profile: the hover says what it is made of (a
    randomised test once met an AttributeError here), with the model valid or not."""
    text = ("profile ball { circle center (0, 0) radius 10 points 8 }\n"
            "solid a = revolve ball levels 2\n"
            "solid apart = a & a move (25, 0, 0)\n")
    shown, _ = hover_text(analyse(text), 3, 8)
    assert "shape expression of 2 revolved copies and 1 boolean" in shown
    shown, _ = hover_text(analyse(text + "solid bad = a + nothere\n"), 4, 8)
    assert "shape expression" in shown and "not known while the model has errors" in shown
