"""Safe XML reading for the XML scene encodings (X3D XML, XMT-A).

Scene files come from anywhere, so the parser is Python's expat driven through
`defusedxml <https://pypi.org/project/defusedxml/>`_: entity declarations (the
"billion laughs" family) and external entities are refused, no DTD or other URL is
ever fetched, and element nesting is limited. Every refusal and every syntax error
is a :class:`~pyafx.base.errors.ParseError` naming ``file:line:col``.

The result is a small tree of :class:`Element` (tag, attributes in file order,
children, line and column), which is all the scene readers need.
"""

from __future__ import annotations

import io
import xml.sax
import xml.sax.xmlreader
from dataclasses import dataclass, field

from defusedxml import DefusedXmlException, ExternalReferenceForbidden
from defusedxml.expatreader import DefusedExpatParser

from pyafx.base.errors import Location, ParseError

#: Elements nested deeper than this are refused (scenes stay far below it).
MAX_DEPTH = 400


@dataclass
class Element:
    """One XML element.

    Attributes
    ----------
    tag : str
        The name as written (prefix included; the readers check namespaces themselves).
    attrib : dict of str to str
        Attribute values after XML decoding, in file order.
    children : list of Element
    line, col : int
        1-based position of the start tag.
    text : str
        Character data directly inside the element (whitespace included).
    """

    tag: str
    attrib: dict[str, str]
    line: int
    col: int
    children: list["Element"] = field(default_factory=list)
    text: str = ""

    def location(self, filename: str | None) -> Location:
        return Location(filename, self.line, self.col)


class _TooDeep(Exception):
    pass


class _Skipped(Exception):
    pass


class _SafeParser(DefusedExpatParser):
    """defusedxml's expat reader, but a DOCTYPE's external subset is skipped, not refused.

    X3D files name their DTD by URL; expat reports it through the external-entity
    hook (with no entity context), and we simply never load it. Every other external
    reference is refused (entity declarations are refused before any can be used).
    """

    def __init__(self):
        super().__init__(forbid_dtd=False, forbid_entities=True, forbid_external=True)
        self.setFeature(xml.sax.handler.feature_external_ges, False)
        self.setFeature(xml.sax.handler.feature_external_pes, False)

    def reset(self):
        super().reset()
        self._parser.ExternalEntityRefHandler = self._external_ref

    @staticmethod
    def _external_ref(context, base, sysid, pubid):
        if context is None:
            return 1  # the external DTD subset: not fetched, not read
        raise ExternalReferenceForbidden(context, base, sysid, pubid)


class _Builder(xml.sax.handler.ContentHandler):
    def __init__(self, max_depth: int):
        super().__init__()
        self.max_depth = max_depth
        self.stack: list[Element] = []
        self.root: Element | None = None
        self._locator = None

    def setDocumentLocator(self, locator) -> None:  # noqa: N802 (SAX API)
        self._locator = locator

    def position(self) -> tuple[int | None, int | None]:
        if self._locator is None:
            return None, None
        return self._locator.getLineNumber(), self._locator.getColumnNumber() + 1

    def startElement(self, name, attrs) -> None:  # noqa: N802
        line, col = self.position()
        if len(self.stack) >= self.max_depth:
            raise _TooDeep(line, col)
        el = Element(name, {k: attrs[k] for k in attrs.getNames()}, line or 0, col or 0)
        if self.stack:
            self.stack[-1].children.append(el)
        else:
            self.root = el
        self.stack.append(el)

    def endElement(self, name) -> None:  # noqa: N802
        self.stack.pop()

    def skippedEntity(self, name) -> None:  # noqa: N802
        # Only possible with an external DTD, which is never read.
        raise _Skipped(name, *self.position())

    def characters(self, content) -> None:
        if self.stack:
            self.stack[-1].text += content


def parse_xml(data: bytes | str, filename: str | None = None, *, max_depth: int = MAX_DEPTH) -> Element:
    """Parse an XML document safely into an :class:`Element` tree.

    Parameters
    ----------
    data : bytes or str
        The document (bytes keep the encoding declared in the XML declaration).
    filename : str, optional
        Named in error messages.
    max_depth : int
        Deepest element nesting accepted.

    Returns
    -------
    Element
        The root element.

    Raises
    ------
    ParseError
        Malformed XML, an entity declaration or external entity, or nesting deeper
        than ``max_depth``; the message starts with ``file:line:col``.

    Examples
    --------
    >>> root = parse_xml(b'<a x="1"><b/></a>')
    >>> root.tag, root.attrib, root.children[0].tag, root.children[0].line
    ('a', {'x': '1'}, 'b', 1)
    >>> parse_xml(b'<!DOCTYPE a [<!ENTITY e "x">]><a>&e;</a>', "bad.xml")
    Traceback (most recent call last):
    ...
    pyafx.base.errors.ParseError: bad.xml:1:25: XML entity declarations are refused (entity 'e'): ...
    """
    if isinstance(data, str):
        data = data.encode("utf-8")
    builder = _Builder(max_depth)
    try:
        # DTDs are allowed (X3D files name theirs) but never fetched; entities are refused.
        parser = _SafeParser()
        parser.setContentHandler(builder)
        src = xml.sax.xmlreader.InputSource()
        src.setByteStream(io.BytesIO(data))
        parser.parse(src)
    except xml.sax.SAXParseException as e:
        raise ParseError(f"malformed XML: {e.getMessage()}",
                         Location(filename, e.getLineNumber(), e.getColumnNumber() + 1)) from None
    except _TooDeep as e:
        line, col = e.args
        raise ParseError(f"XML elements nested deeper than {max_depth} levels",
                         Location(filename, line, col)) from None
    except _Skipped as e:
        name, line, col = e.args
        raise ParseError(f"XML entity reference &{name}; refused: entities are never expanded",
                         Location(filename, line, col)) from None
    except DefusedXmlException as e:
        line, col = builder.position()
        what = type(e).__name__
        name = getattr(e, "name", None)
        if what == "EntitiesForbidden":
            msg = (f"XML entity declarations are refused (entity {name!r}): entity expansion "
                   f"is a denial-of-service risk")
        elif what == "ExternalReferenceForbidden":
            msg = (f"XML external entities are refused (system id {getattr(e, 'sysid', None)!r}): "
                   f"a scene never reads files or URLs through XML")
        else:
            msg = f"XML construct refused: {e}"
        raise ParseError(msg, Location(filename, line, col)) from None
    except (ValueError, LookupError) as e:  # an unknown or impossible encoding name in the XML declaration
        raise ParseError(f"malformed XML: {e}", Location(filename, 1, 1)) from None
    if builder.root is None:
        raise ParseError("empty XML document", Location(filename, 1, 1))
    return builder.root


def is_xml(data: bytes | str) -> bool:
    """Does this text start like an XML document (``<?xml`` or ``<``)?"""
    head = data[:64].lstrip() if isinstance(data, str) else data[:64].lstrip().decode("latin-1")
    return head.lstrip("\ufeff").startswith("<")


__all__ = ["Element", "parse_xml", "is_xml", "MAX_DEPTH"]
