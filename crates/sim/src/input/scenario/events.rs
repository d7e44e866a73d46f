//! `[[event]]`: the table of keys each kind reads ([`Fields`]), the grid events (load steps,
//! trips, joins) and the dispatch of the attack kinds to their own modules
//! ([`crate::attack::Spec::parse`]). A key no kind read is refused, naming the keys the kind
//! takes; a key of the wrong TOML type is refused with its line.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::Range;

use toml::{Spanned, Value};

use super::validate::{Cx, Rule, list_ids, unknown_bus, unknown_der};
use super::{Bus, Der, Event, EventKind, Load};
use crate::attack;
use crate::keys::{Keys, ScenarioError};

type Result<T> = std::result::Result<T, ScenarioError>;

/// One `[[event]]` as written: every key with the span of its value.
pub(crate) type RawEvent = BTreeMap<String, Spanned<Value>>;

/// The grid events' kinds, then the attacks'.
const GRID_KINDS: [&str; 3] = ["load", "trip", "join"];

/// The keys of one `[[event]]`, read by its kind; each read is remembered so that
/// [`Fields::finish`] can refuse the keys nobody read.
pub(crate) struct Fields<'a> {
    cx: &'a Cx<'a>,
    table: &'a RawEvent,
    /// Span of the `[[event]]` table (for missing keys).
    span: Range<usize>,
    kind: &'a str,
    ders: &'a [Der],
    /// The grid's buses, and whether they were listed (`[[grid.bus]]`) or the implicit one.
    buses: &'a [Bus],
    bus_listed: bool,
    read: RefCell<Vec<&'static str>>,
}

impl<'a> Fields<'a> {
    fn key(key: &str) -> String {
        format!("event.{key}")
    }

    fn get(&self, key: &'static str) -> Option<&'a Spanned<Value>> {
        self.read.borrow_mut().push(key);
        self.table.get(key)
    }

    fn type_error(&self, key: &'static str, v: &Spanned<Value>, expected: &str) -> ScenarioError {
        self.cx.err(
            &v.span(),
            &Self::key(key),
            format!(
                "invalid type: {} `{}`, expected {expected}",
                v.get_ref().type_str(),
                v.get_ref()
            ),
        )
    }

    fn number(&self, key: &'static str) -> Result<Option<Spanned<f64>>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let x = match v.get_ref() {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            _ => return Err(self.type_error(key, v, "a number")),
        };
        Ok(Some(Spanned::new(v.span(), x)))
    }

    fn checked(&self, key: &'static str, unit: &str, rule: Rule) -> Result<Option<f64>> {
        match self.number(key)? {
            None => Ok(None),
            Some(v) => self.cx.checked(&v, &Self::key(key), unit, rule).map(Some),
        }
    }

    /// The items of `key`'s value, a non-empty array (`expected` names it, `item` the one
    /// thing it lists), each read by `read` from the whole value (its span), the item and the
    /// items read before it.
    fn list<T>(
        &self,
        key: &'static str,
        expected: &str,
        item: &str,
        read: impl Fn(&Spanned<Value>, &Value, &[T]) -> Result<T>,
    ) -> Result<Option<Vec<T>>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let Value::Array(items) = v.get_ref() else {
            return Err(self.type_error(key, v, expected));
        };
        if items.is_empty() {
            return Err(self.err(key, format!("must list at least one {item}")));
        }
        let mut out = Vec::with_capacity(items.len());
        for x in items {
            let one = read(v, x, &out)?;
            out.push(one);
        }
        Ok(Some(out))
    }

    fn numbers(&self, key: &'static str, v: &Spanned<Value>, expected: &str) -> Result<Vec<f64>> {
        let Value::Array(items) = v.get_ref() else {
            return Err(self.type_error(key, v, expected));
        };
        items
            .iter()
            .map(|x| match x {
                Value::Float(x) => Ok(*x),
                Value::Integer(i) => Ok(*i as f64),
                _ => Err(self.type_error(key, v, expected)),
            })
            .collect()
    }

    fn der(&self, key: &'static str, what: &str) -> Result<(usize, Range<usize>)> {
        let Some(v) = self.get(key) else {
            return Err(self.missing(key, what));
        };
        self.der_value(key, v)
    }

    /// The DER (index) that `v`, the value of `key`, names, and its span.
    fn der_value(&self, key: &'static str, v: &Spanned<Value>) -> Result<(usize, Range<usize>)> {
        let Value::Integer(i) = v.get_ref() else {
            return Err(self.type_error(key, v, "an integer DER id"));
        };
        let id = self
            .cx
            .der_id(&Spanned::new(v.span(), *i), &Self::key(key))?;
        match self.ders.binary_search_by_key(&id, |d| d.id) {
            Ok(der) => Ok((der, v.span())),
            Err(_) => Err(self
                .cx
                .err(&v.span(), &Self::key(key), unknown_der(id, self.ders))),
        }
    }

    /// Refuses the keys no one read, naming those of the kind.
    fn finish(&self) -> Result<()> {
        let read = self.read.borrow();
        for (key, v) in self.table {
            if key == "at" || key == "kind" || read.contains(&key.as_str()) {
                continue;
            }
            let mut takes: Vec<&str> = vec!["at", "kind"];
            takes.extend(read.iter().copied().filter(|k| *k != "at"));
            return Err(self.cx.err(
                &v.span(),
                &format!("event.{key}"),
                format!(
                    "`{key}` does not belong to a kind = \"{}\" event (it takes {})",
                    self.kind,
                    takes.join(", ")
                ),
            ));
        }
        Ok(())
    }
}

impl Keys for Fields<'_> {
    fn err(&self, key: &'static str, message: String) -> ScenarioError {
        let span = self.table.get(key).map_or(self.span.clone(), |v| v.span());
        self.cx.err(&span, &Self::key(key), message)
    }

    fn missing(&self, key: &'static str, what: &str) -> ScenarioError {
        self.cx
            .err(&self.span, &Self::key(key), format!("missing; {what}"))
    }

    fn finite(&self, key: &'static str, unit: &str) -> Result<Option<f64>> {
        self.checked(key, unit, Rule::Finite)
    }

    fn positive(&self, key: &'static str, unit: &str) -> Result<Option<f64>> {
        self.checked(key, unit, Rule::Positive)
    }

    fn non_negative(&self, key: &'static str, unit: &str) -> Result<Option<f64>> {
        self.checked(key, unit, Rule::NonNegative)
    }

    fn unit_fraction(&self, key: &'static str) -> Result<Option<f64>> {
        let Some(v) = self.number(key)? else {
            return Ok(None);
        };
        let x = self.cx.checked(&v, &Self::key(key), "", Rule::Positive)?;
        if x > 1.0 {
            return Err(self.err(
                key,
                format!("must be in (0, 1], got {}", self.cx.quote_num(&v)),
            ));
        }
        Ok(Some(x))
    }

    fn later_than(&self, key: &'static str, name: &str, after: f64) -> Result<Option<f64>> {
        let Some(v) = self.number(key)? else {
            return Ok(None);
        };
        let x = self.cx.checked(&v, &Self::key(key), "s", Rule::Finite)?;
        if x <= after {
            return Err(self.err(
                key,
                format!(
                    "must be later than {name} = {after} s, got {}",
                    self.cx.quote_num(&v)
                ),
            ));
        }
        Ok(Some(x))
    }

    fn point(&self, key: &'static str) -> Result<Option<[f64; 2]>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let xy = self.numbers(key, v, "a point [x, y]")?;
        self.cx
            .point(&Spanned::new(v.span(), xy), &Self::key(key))
            .map(Some)
    }

    fn points(&self, key: &'static str) -> Result<Option<Vec<[f64; 2]>>> {
        let expected = "a list of points [[x, y], …]";
        self.list(key, expected, "point [x, y]", |v, item, _| {
            let xy = self.numbers(key, &Spanned::new(v.span(), item.clone()), expected)?;
            self.cx.point(&Spanned::new(v.span(), xy), &Self::key(key))
        })
    }

    fn choice(&self, key: &'static str, options: &[&'static str]) -> Result<Option<&'static str>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let Value::String(s) = v.get_ref() else {
            return Err(self.type_error(key, v, "a string"));
        };
        options
            .iter()
            .find(|o| *o == s)
            .copied()
            .map(Some)
            .ok_or_else(|| {
                self.err(
                    key,
                    format!("unknown value \"{s}\", expected one of {}", quoted(options)),
                )
            })
    }

    fn bus(&self, key: &'static str) -> Result<Option<usize>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let Value::String(id) = v.get_ref() else {
            return Err(self.type_error(key, v, "a bus id (a string)"));
        };
        self.buses
            .iter()
            .position(|b| &b.id == id)
            .map(Some)
            .ok_or_else(|| self.err(key, unknown_bus(id, self.buses, self.bus_listed)))
    }

    fn ders(&self, key: &'static str) -> Result<Option<Vec<usize>>> {
        let expected = "a list of DER ids [1, 2, …]";
        self.list(key, expected, "DER id", |v, item, before| {
            let Value::Integer(i) = item else {
                return Err(self.type_error(key, v, expected));
            };
            let id = self
                .cx
                .der_id(&Spanned::new(v.span(), *i), &Self::key(key))?;
            let Ok(der) = self.ders.binary_search_by_key(&id, |d| d.id) else {
                return Err(self
                    .cx
                    .err(&v.span(), &Self::key(key), unknown_der(id, self.ders)));
            };
            if before.contains(&der) {
                return Err(self.err(key, format!("lists DER {id} twice")));
            }
            Ok(der)
        })
    }

    fn der_id(&self, der: usize) -> u32 {
        self.ders[der].id
    }

    fn der(&self, key: &'static str) -> Result<Option<usize>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        Ok(Some(self.der_value(key, v)?.0))
    }
}

fn quoted(options: &[&str]) -> String {
    options
        .iter()
        .map(|o| format!("`{o}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn events(
    cx: &Cx<'_>,
    raw: Option<&[Spanned<RawEvent>]>,
    (buses, bus_listed): (&[Bus], bool),
    ders: &[Der],
    der_lines: &[usize],
    loads: &[Load],
) -> Result<Vec<Event>> {
    let raw = raw.unwrap_or_default();
    let mut out = Vec::with_capacity(raw.len());
    // (der index, span of the `der` value) of trip/join events, in file order
    let mut der_refs: Vec<Option<(usize, Range<usize>)>> = Vec::with_capacity(raw.len());
    let kinds: Vec<&str> = GRID_KINDS.iter().chain(attack::KINDS).copied().collect();
    for e in raw {
        let table = e.get_ref();
        let span = e.span();
        let mut f = Fields {
            cx,
            table,
            span: span.clone(),
            kind: "",
            ders,
            buses,
            bus_listed,
            read: RefCell::new(Vec::new()),
        };
        let at = match f.number("at")? {
            None => {
                return Err(f.missing("at", "every [[event]] needs the time `at` in s"));
            }
            Some(v) => cx.checked(&v, "event.at", "s", Rule::NonNegative)?,
        };
        let kind = match table.get("kind") {
            None => {
                return Err(f.missing(
                    "kind",
                    &format!(
                        "every [[event]] needs a kind: {}",
                        kinds
                            .iter()
                            .map(|k| format!("\"{k}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            Some(v) => match v.get_ref() {
                Value::String(s) if kinds.contains(&s.as_str()) => s.as_str(),
                Value::String(s) => {
                    return Err(cx.err(
                        &v.span(),
                        "event.kind",
                        format!("unknown variant `{s}`, expected one of {}", quoted(&kinds)),
                    ));
                }
                _ => return Err(f.type_error("kind", v, "a string")),
            },
        };
        f.kind = kind;
        let mut der_ref = None;
        let kind = match kind {
            "load" => {
                let Some(l) = f.get("load") else {
                    return Err(
                        f.missing("load", "a load event needs the id of the load it changes")
                    );
                };
                let Value::String(id) = l.get_ref() else {
                    return Err(f.type_error("load", l, "a string"));
                };
                let Some(load) = loads.iter().position(|x| &x.id == id) else {
                    let known = if loads.is_empty() {
                        "the scenario has no [[load]]".to_owned()
                    } else {
                        format!("loads: {}", list_ids(loads.iter().map(|x| x.id.as_str())))
                    };
                    return Err(cx.err(
                        &l.span(),
                        "event.load",
                        format!("unknown load \"{id}\" ({known})"),
                    ));
                };
                let power = f.req_positive(
                    "power",
                    "W",
                    "a load event needs the new power in W drawn at v_ref",
                )?;
                EventKind::Load { load, power }
            }
            "trip" | "join" => {
                let (der, s) = f.der("der", &format!("a {kind} event needs the id of its DER"))?;
                der_ref = Some((der, s));
                if kind == "trip" {
                    EventKind::Trip { der }
                } else {
                    EventKind::Join { der }
                }
            }
            other => match attack::Spec::parse(other, at, &f) {
                Some(spec) => EventKind::Attack(spec?),
                None => unreachable!("`{other}` is in the kinds checked above"),
            },
        };
        f.finish()?;
        der_refs.push(der_ref);
        out.push(Event { at, kind });
    }

    // Replay trips and joins in time order (stable): a join needs an offline DER, a trip an
    // online one.
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|&a, &b| out[a].at.total_cmp(&out[b].at));
    // per DER: online now, and the last event that changed it (time, line)
    let mut state: Vec<(bool, Option<(f64, usize)>)> =
        ders.iter().map(|d| (d.online, None)).collect();
    for i in order {
        let Some((der, span)) = &der_refs[i] else {
            continue;
        };
        let (online, last) = state[*der];
        let at = out[i].at;
        let id = ders[*der].id;
        let joins = matches!(out[i].kind, EventKind::Join { .. });
        if joins == online {
            let history = match last {
                Some((t, line)) => format!(
                    "it {} at t = {t} s, line {line}",
                    if online { "joined" } else { "tripped" }
                ),
                None if online => format!(
                    "it is online from the start: set online = false in its [[der]] (line {}) \
                     to have it join later",
                    der_lines[*der]
                ),
                None => format!(
                    "it has online = false (line {}) and has not joined yet",
                    der_lines[*der]
                ),
            };
            let message = if joins {
                format!("der {id} cannot join at t = {at} s: it is already online ({history})")
            } else {
                format!("der {id} cannot trip at t = {at} s: it is offline ({history})")
            };
            return Err(cx.err(span, "event.der", message));
        }
        state[*der] = (joins, Some((at, cx.line_at(span.start))));
    }
    Ok(out)
}
