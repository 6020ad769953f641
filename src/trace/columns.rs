//! Rows turned into Arrow columns through their `Serialize` impls, the ones the CSV
//! writer uses, so the two formats cannot disagree on a field's name or text. A column's
//! type is its field's Rust type (u64 is UInt64, f64 Float64, ...); every string (an
//! enum's text, a UAV id, a reason) is a dictionary-encoded column, with the empty string
//! (what the CSV writes for "none") as null.

use std::sync::Arc;

use arrow_array::builder::{
    BooleanBuilder, Float64Builder, Int32Builder, Int64Builder, StringDictionaryBuilder,
    UInt32Builder, UInt64Builder,
};
use arrow_array::types::Int32Type;
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use serde::Serialize;
use serde::ser::{self, Impossible};

/// The numeric columns that may be empty, with their type, since a `None` tells serde
/// nothing of its type. `sinr_db` is a plain f64 whose NaN means "no serving link" and is
/// written as null; any other NaN stays NaN.
const NULLABLE: [(&str, Kind); 8] = [
    ("serving", Kind::U64),
    ("sinr_db", Kind::F64),
    ("llm_p50_ms", Kind::F64),
    ("llm_p95_ms", Kind::F64),
    ("prompt_tokens", Kind::U32),
    ("completion_tokens", Kind::U32),
    ("cached_tokens", Kind::U32),
    ("uncached_tokens", Kind::U32),
];

/// A column's Arrow type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Bool,
    I32,
    I64,
    U32,
    U64,
    F64,
    Str,
}

/// One field's value as serde hands it over.
#[derive(Debug)]
enum Value<'a> {
    Null,
    Bool(bool),
    I32(i32),
    I64(i64),
    U32(u32),
    U64(u64),
    F64(f64),
    Str(&'a str),
}

impl Value<'_> {
    fn kind(&self) -> Option<Kind> {
        Some(match self {
            Value::Null => return None,
            Value::Bool(_) => Kind::Bool,
            Value::I32(_) => Kind::I32,
            Value::I64(_) => Kind::I64,
            Value::U32(_) => Kind::U32,
            Value::U64(_) => Kind::U64,
            Value::F64(_) => Kind::F64,
            Value::Str(_) => Kind::Str,
        })
    }

    /// The value as the CSV writes it, for a column that holds text.
    fn text(&self) -> String {
        match self {
            Value::Null => String::new(),
            Value::Bool(v) => v.to_string(),
            Value::I32(v) => v.to_string(),
            Value::I64(v) => v.to_string(),
            Value::U32(v) => v.to_string(),
            Value::U64(v) => v.to_string(),
            Value::F64(v) => ryu::Buffer::new().format(*v).to_string(),
            Value::Str(v) => v.to_string(),
        }
    }
}

/// A column's values so far.
enum Builder {
    /// No value has told the type yet: this many nulls so far.
    Unknown(usize),
    Bool(BooleanBuilder),
    I32(Int32Builder),
    I64(Int64Builder),
    U32(UInt32Builder),
    U64(UInt64Builder),
    F64(Float64Builder),
    Str(StringDictionaryBuilder<Int32Type>),
}

impl Builder {
    /// An empty builder of `kind` holding `nulls` nulls.
    fn new(kind: Kind, nulls: usize) -> Builder {
        let mut builder = match kind {
            Kind::Bool => Builder::Bool(BooleanBuilder::new()),
            Kind::I32 => Builder::I32(Int32Builder::new()),
            Kind::I64 => Builder::I64(Int64Builder::new()),
            Kind::U32 => Builder::U32(UInt32Builder::new()),
            Kind::U64 => Builder::U64(UInt64Builder::new()),
            Kind::F64 => Builder::F64(Float64Builder::new()),
            Kind::Str => Builder::Str(StringDictionaryBuilder::new()),
        };
        for _ in 0..nulls {
            builder.append_null();
        }
        builder
    }

    fn append_null(&mut self) {
        match self {
            Builder::Unknown(nulls) => *nulls += 1,
            Builder::Bool(b) => b.append_null(),
            Builder::I32(b) => b.append_null(),
            Builder::I64(b) => b.append_null(),
            Builder::U32(b) => b.append_null(),
            Builder::U64(b) => b.append_null(),
            Builder::F64(b) => b.append_null(),
            Builder::Str(b) => b.append_null(),
        }
    }

    /// Appends a value of the builder's own type; any value goes into a text column as
    /// its text. Returns the value back when it fits neither.
    fn append<'a>(&mut self, value: Value<'a>) -> Result<(), Value<'a>> {
        match (self, value) {
            (Builder::Bool(b), Value::Bool(v)) => b.append_value(v),
            (Builder::I32(b), Value::I32(v)) => b.append_value(v),
            (Builder::I64(b), Value::I64(v)) => b.append_value(v),
            (Builder::U32(b), Value::U32(v)) => b.append_value(v),
            (Builder::U64(b), Value::U64(v)) => b.append_value(v),
            (Builder::F64(b), Value::F64(v)) => b.append_value(v),
            (Builder::Str(b), Value::Str(v)) => {
                b.append_value(v);
            }
            (Builder::Str(b), other) => {
                b.append_value(other.text());
            }
            (_, other) => return Err(other),
        }
        Ok(())
    }

    /// The values so far as an array and its type; the builder starts empty again (a
    /// column still untyped becomes text).
    fn finish(&mut self) -> (ArrayRef, DataType) {
        if let Builder::Unknown(nulls) = *self {
            *self = Builder::new(Kind::Str, nulls);
        }
        let array: ArrayRef = match self {
            Builder::Unknown(_) => unreachable!("typed above"),
            Builder::Bool(b) => Arc::new(b.finish()),
            Builder::I32(b) => Arc::new(b.finish()),
            Builder::I64(b) => Arc::new(b.finish()),
            Builder::U32(b) => Arc::new(b.finish()),
            Builder::U64(b) => Arc::new(b.finish()),
            Builder::F64(b) => Arc::new(b.finish()),
            Builder::Str(b) => Arc::new(b.finish()),
        };
        let data_type = array.data_type().clone();
        (array, data_type)
    }
}

/// One column: its field name, whether it may hold nulls, its values.
struct Column {
    name: &'static str,
    nullable: bool,
    builder: Builder,
}

impl Column {
    fn new(name: &'static str) -> Column {
        match NULLABLE.iter().find(|(hinted, _)| *hinted == name) {
            Some((_, kind)) => Column {
                name,
                nullable: true,
                builder: Builder::new(*kind, 0),
            },
            None => Column {
                name,
                nullable: false,
                builder: Builder::Unknown(0),
            },
        }
    }

    /// The values so far; a column no value has typed yet is text, and optional.
    fn finish(&mut self) -> (ArrayRef, DataType) {
        if matches!(self.builder, Builder::Unknown(_)) {
            self.nullable = true;
        }
        self.builder.finish()
    }

    fn push(&mut self, value: Value<'_>) -> Result<(), RowError> {
        let value = match value {
            Value::Str("") => Value::Null,
            Value::F64(v) if v.is_nan() && self.nullable => Value::Null,
            value => value,
        };
        if let Builder::Unknown(nulls) = self.builder
            && let Some(kind) = value.kind()
        {
            // Text may be empty anywhere; a column whose first rows were empty is optional.
            self.nullable = kind == Kind::Str || nulls > 0;
            self.builder = Builder::new(kind, nulls);
        }
        match value {
            Value::Null if self.nullable || matches!(self.builder, Builder::Unknown(_)) => {
                self.builder.append_null();
                Ok(())
            }
            Value::Null => Err(RowError(format!(
                "column '{}' got an empty value but holds no empty ones (add it to NULLABLE)",
                self.name
            ))),
            value => self.builder.append(value).map_err(|value| {
                RowError(format!(
                    "column '{}' got {value:?} of another type",
                    self.name
                ))
            }),
        }
    }
}

/// The rows of one trace, held as Arrow columns until they are written.
pub struct Columns {
    columns: Vec<Column>,
    rows: usize,
    /// Fixed by the first batch, so every part of a trace has one schema.
    schema: Option<SchemaRef>,
}

impl Columns {
    /// No rows yet; the first row names the columns.
    pub fn new() -> Columns {
        Columns {
            columns: Vec::new(),
            rows: 0,
            schema: None,
        }
    }

    /// Rows held since the last batch.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Appends one row: a struct, or a tuple of structs whose fields follow each other.
    pub fn push(&mut self, row: &impl Serialize) -> Result<(), RowError> {
        let mut fields = RowSerializer {
            columns: self,
            at: 0,
        };
        row.serialize(&mut fields)?;
        let at = fields.at;
        if at != self.columns.len() {
            return Err(RowError(format!(
                "a row of {at} fields after rows of {}",
                self.columns.len()
            )));
        }
        self.rows += 1;
        Ok(())
    }

    /// The rows held as one batch, leaving none.
    pub fn take_batch(&mut self) -> anyhow::Result<RecordBatch> {
        let (arrays, types): (Vec<ArrayRef>, Vec<DataType>) =
            self.columns.iter_mut().map(Column::finish).unzip();
        let schema = self.schema.get_or_insert_with(|| {
            let fields: Vec<Field> = (self.columns.iter().zip(types))
                .map(|(column, data_type)| Field::new(column.name, data_type, column.nullable))
                .collect();
            Arc::new(Schema::new(fields))
        });
        self.rows = 0;
        Ok(RecordBatch::try_new(schema.clone(), arrays)?)
    }

    /// The column a row's field at `at` goes to; the first row creates them.
    fn column(&mut self, at: usize, name: &'static str) -> Result<&mut Column, RowError> {
        if at == self.columns.len() && self.rows == 0 && self.schema.is_none() {
            self.columns.push(Column::new(name));
        }
        match self.columns.get_mut(at) {
            Some(column) if column.name == name => Ok(column),
            Some(column) => Err(RowError(format!(
                "field '{name}' where earlier rows had '{}'",
                column.name
            ))),
            None => Err(RowError(format!(
                "field '{name}' beyond earlier rows' fields"
            ))),
        }
    }
}

/// Why a row could not become columns: a row type this module does not handle.
#[derive(Debug)]
pub struct RowError(String);

impl std::fmt::Display for RowError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RowError {}

impl ser::Error for RowError {
    fn custom<T: std::fmt::Display>(msg: T) -> RowError {
        RowError(msg.to_string())
    }
}

/// Refuses the serde shapes a trace row never has.
macro_rules! refuse {
    ($($method:ident($($arg:ty),*) -> $ok:ty;)*) => {
        $(fn $method(self, $(_: $arg),*) -> Result<$ok, RowError> {
            Err(RowError(concat!("a trace field cannot be serialised by ", stringify!($method)).into()))
        })*
    };
}

/// Walks a row's fields, handing each to its column.
struct RowSerializer<'c> {
    columns: &'c mut Columns,
    at: usize,
}

impl<'c> ser::Serializer for &mut RowSerializer<'c> {
    type Ok = ();
    type Error = RowError;
    type SerializeSeq = Impossible<(), RowError>;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Impossible<(), RowError>;
    type SerializeTupleVariant = Impossible<(), RowError>;
    type SerializeMap = Impossible<(), RowError>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<(), RowError>;

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, RowError> {
        Ok(self)
    }

    fn serialize_tuple(self, _: usize) -> Result<Self, RowError> {
        Ok(self)
    }

    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<(), RowError> {
        Err(RowError(
            "a trace row is a struct or a tuple of structs".into(),
        ))
    }

    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: &T,
    ) -> Result<(), RowError> {
        Err(RowError(
            "a trace row is a struct or a tuple of structs".into(),
        ))
    }

    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), RowError> {
        Err(RowError(
            "a trace row is a struct or a tuple of structs".into(),
        ))
    }

    refuse! {
        serialize_bool(bool) -> ();
        serialize_i8(i8) -> ();
        serialize_i16(i16) -> ();
        serialize_i32(i32) -> ();
        serialize_i64(i64) -> ();
        serialize_u8(u8) -> ();
        serialize_u16(u16) -> ();
        serialize_u32(u32) -> ();
        serialize_u64(u64) -> ();
        serialize_f32(f32) -> ();
        serialize_f64(f64) -> ();
        serialize_char(char) -> ();
        serialize_str(&str) -> ();
        serialize_bytes(&[u8]) -> ();
        serialize_none() -> ();
        serialize_unit() -> ();
        serialize_unit_struct(&'static str) -> ();
        serialize_unit_variant(&'static str, u32, &'static str) -> ();
        serialize_seq(Option<usize>) -> Self::SerializeSeq;
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct;
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant;
        serialize_map(Option<usize>) -> Self::SerializeMap;
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant;
    }
}

impl ser::SerializeStruct for &mut RowSerializer<'_> {
    type Ok = ();
    type Error = RowError;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        name: &'static str,
        value: &T,
    ) -> Result<(), RowError> {
        let column = self.columns.column(self.at, name)?;
        self.at += 1;
        value.serialize(CellSerializer { column })
    }

    fn end(self) -> Result<(), RowError> {
        Ok(())
    }
}

impl ser::SerializeTuple for &mut RowSerializer<'_> {
    type Ok = ();
    type Error = RowError;

    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), RowError> {
        value.serialize(&mut **self)
    }

    fn end(self) -> Result<(), RowError> {
        Ok(())
    }
}

/// Hands one field's value to its column.
struct CellSerializer<'c> {
    column: &'c mut Column,
}

impl ser::Serializer for CellSerializer<'_> {
    type Ok = ();
    type Error = RowError;
    type SerializeSeq = Impossible<(), RowError>;
    type SerializeTuple = Impossible<(), RowError>;
    type SerializeTupleStruct = Impossible<(), RowError>;
    type SerializeTupleVariant = Impossible<(), RowError>;
    type SerializeMap = Impossible<(), RowError>;
    type SerializeStruct = Impossible<(), RowError>;
    type SerializeStructVariant = Impossible<(), RowError>;

    fn serialize_bool(self, v: bool) -> Result<(), RowError> {
        self.column.push(Value::Bool(v))
    }

    fn serialize_i8(self, v: i8) -> Result<(), RowError> {
        self.column.push(Value::I32(v.into()))
    }

    fn serialize_i16(self, v: i16) -> Result<(), RowError> {
        self.column.push(Value::I32(v.into()))
    }

    fn serialize_i32(self, v: i32) -> Result<(), RowError> {
        self.column.push(Value::I32(v))
    }

    fn serialize_i64(self, v: i64) -> Result<(), RowError> {
        self.column.push(Value::I64(v))
    }

    fn serialize_u8(self, v: u8) -> Result<(), RowError> {
        self.column.push(Value::U32(v.into()))
    }

    fn serialize_u16(self, v: u16) -> Result<(), RowError> {
        self.column.push(Value::U32(v.into()))
    }

    fn serialize_u32(self, v: u32) -> Result<(), RowError> {
        self.column.push(Value::U32(v))
    }

    fn serialize_u64(self, v: u64) -> Result<(), RowError> {
        self.column.push(Value::U64(v))
    }

    fn serialize_f32(self, v: f32) -> Result<(), RowError> {
        self.column.push(Value::F64(v.into()))
    }

    fn serialize_f64(self, v: f64) -> Result<(), RowError> {
        self.column.push(Value::F64(v))
    }

    fn serialize_char(self, v: char) -> Result<(), RowError> {
        self.column.push(Value::Str(v.encode_utf8(&mut [0; 4])))
    }

    fn serialize_str(self, v: &str) -> Result<(), RowError> {
        self.column.push(Value::Str(v))
    }

    fn serialize_none(self) -> Result<(), RowError> {
        self.column.push(Value::Null)
    }

    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), RowError> {
        value.serialize(self)
    }

    fn serialize_unit(self) -> Result<(), RowError> {
        self.column.push(Value::Null)
    }

    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), RowError> {
        self.column.push(Value::Str(variant))
    }

    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), RowError> {
        value.serialize(self)
    }

    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), RowError> {
        Err(RowError(format!(
            "field '{}' is an enum with data",
            self.column.name
        )))
    }

    refuse! {
        serialize_bytes(&[u8]) -> ();
        serialize_unit_struct(&'static str) -> ();
        serialize_seq(Option<usize>) -> Self::SerializeSeq;
        serialize_tuple(usize) -> Self::SerializeTuple;
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct;
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant;
        serialize_map(Option<usize>) -> Self::SerializeMap;
        serialize_struct(&'static str, usize) -> Self::SerializeStruct;
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant;
    }
}
